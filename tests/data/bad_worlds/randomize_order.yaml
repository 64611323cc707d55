# randomize lo above hi on y: line 8.
ilbert: 1
name: bad_randomize
entities:
  - name: trash
    shape: {kind: box, size: [0.06, 0.045, 0.1]}
    position: [0.45, 0.25, 0.05]
    randomize: {lo: [0.0, 0.1, 0.0], hi: [0.0, -0.1, 0.0]}
