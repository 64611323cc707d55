# A cylinder without its radius: line 6 (the shape).
ilbert: 1
name: bad_missing_radius
entities:
  - name: trashcan
    shape: {kind: cylinder, height: 0.28, hollow: true}
    position: [0.45, -0.25, 0.14]
    fixture: true
