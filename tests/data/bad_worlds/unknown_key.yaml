# An unknown key in an entity (a typo of `position`): line 6.
ilbert: 1
name: bad_unknown_key
entities:
  - name: trash
    postion: [0.45, 0.25, 0.05]
    shape: {kind: box, size: [0.06, 0.045, 0.1]}
