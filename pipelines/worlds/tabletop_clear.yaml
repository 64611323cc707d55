# yaml-language-server: $schema=../../schemas/world.schema.json
#
# Three objects of different shapes (a block, a can, a ball) to put into one
# box, in any order. Each lies in its own area along y, placed independently.
ilbert: 1
name: tabletop_clear
description: A block, a can and a ball to clear into the box.
entities:
  - name: table
    description: The table top.
    fixture: true
    shape: {kind: box, size: [1.0, 1.5, 0.04]}
    position: [0.45, 0.0, -0.02]

  - name: box
    description: Open box, 24 x 24 x 8 cm.
    fixture: true
    shape: {kind: box, size: [0.24, 0.24, 0.08], hollow: true, wall: 0.005}
    position: [0.45, -0.30, 0.04]

  # Where each object goes in the box (markers, no shape): side by side
  # along y, 7 cm apart. Dropped onto one point they would stack 17 cm high
  # in the 8 cm box, and the last one would stand above the rim.
  - name: block_spot
    description: The block's place in the box.
    fixture: true
    position: [0.45, -0.37, 0.04]

  - name: can_spot
    description: The can's place in the box.
    fixture: true
    position: [0.45, -0.30, 0.04]

  - name: ball_spot
    description: The ball's place in the box.
    fixture: true
    position: [0.45, -0.23, 0.04]

  - name: block
    description: A block, 3 cm between the fingers, 6 cm long, 4 cm high.
    shape: {kind: box, size: [0.06, 0.03, 0.04]}
    position: [0.45, 0.00, 0.02]
    randomize: {lo: [-0.02, -0.06, 0.0], hi: [0.02, 0.06, 0.0]}

  - name: can
    description: A can, 4 cm across and 8 cm high.
    shape: {kind: cylinder, radius: 0.02, height: 0.08}
    position: [0.45, 0.22, 0.04]
    randomize: {lo: [-0.02, -0.06, 0.0], hi: [0.02, 0.06, 0.0]}

  - name: ball
    description: A ball, 5 cm across.
    shape: {kind: sphere, radius: 0.025}
    position: [0.45, 0.44, 0.025]
    randomize: {lo: [-0.02, -0.06, 0.0], hi: [0.02, 0.06, 0.0]}

gripper:
  home: [0.30, 0.20, 0.30]
