# Only boxes and cylinders can be hollow: line 6, at `hollow`.
ilbert: 1
name: bad_hollow_sphere
entities:
  - name: ball
    shape: {kind: sphere, radius: 0.05, hollow: true}
    position: [0.45, 0.0, 0.05]
