# A format version this kernel does not read: line 2.
ilbert: 2
name: bad_version
entities:
  - name: trash
    shape: {kind: box, size: [0.06, 0.045, 0.1]}
    position: [0.45, 0.25, 0.05]
