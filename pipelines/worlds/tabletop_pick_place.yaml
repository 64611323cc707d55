# yaml-language-server: $schema=../../schemas/world.schema.json
#
# One cube and one open box: the smallest pick-and-place task
# (pipelines/pick_place.yaml, docs/tasks.md).
ilbert: 1
name: tabletop_pick_place
description: A cube to put into an open box.
entities:
  - name: table
    description: The table top.
    fixture: true
    shape: {kind: box, size: [1.0, 1.5, 0.04]}
    position: [0.45, 0.0, -0.02]

  - name: box
    description: Open box, 18 x 18 x 10 cm.
    fixture: true
    shape: {kind: box, size: [0.18, 0.18, 0.10], hollow: true, wall: 0.005}
    position: [0.45, -0.25, 0.05]

  - name: cube
    description: A 5 cm cube.
    shape: {kind: box, size: [0.05, 0.05, 0.05]}
    position: [0.45, 0.20, 0.025]
    randomize: {lo: [-0.03, -0.08, 0.0], hi: [0.03, 0.08, 0.0]}

gripper:
  home: [0.30, 0.05, 0.30]
