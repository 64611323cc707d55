# A box with a negative extent: World::load names line 7.
ilbert: 1
name: bad_negative_size
entities:
  - name: table
    fixture: true
    shape: {kind: box, size: [1.0, 1.5, -0.04]}
    position: [0.45, 0.0, -0.02]
