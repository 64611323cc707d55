# Two entities named trash: the second is reported at line 8.
ilbert: 1
name: bad_duplicate
entities:
  - name: trash
    shape: {kind: box, size: [0.06, 0.045, 0.1]}
    position: [0.45, 0.25, 0.05]
  - name: trash
    shape: {kind: sphere, radius: 0.03}
    position: [0.45, 0.0, 0.05]
