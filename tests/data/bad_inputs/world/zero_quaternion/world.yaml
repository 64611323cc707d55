#
# The trash-disposal table of the paper (§4.1, Figure 2): an empty tetrapack
# placed somewhere in a marked area, a trashcan, its lid set aside on a
# drop-off mat. World frame: x away from the robot, y to its left, z up; the
# table top is z = 0. Everything is laid out along y (can, trash area, mat),
# as the paper's Figure 3B reports placements along one axis, so that every
# condition feature changes monotonically along each move (docs/simulator.md).
ilbert: 1
name: tabletop_trash
description: Trash disposal tabletop of ILBERT (paper §4.1).
entities:
  - name: table
    description: The table top.
    fixture: true
    shape: {kind: box, size: [1.0, 1.5, 0.04]}
    position: [0.45, 0.0, -0.02]

  - name: trash
    description: Empty tetrapack (6 x 4.5 x 10 cm), placed in the marked area before each demonstration.
    shape: {kind: box, size: [0.06, 0.045, 0.10]}
    position: [0.45, 0.25, 0.05]
    orientation: [0, 0, 0, 0]
    # The marked (green) area: 30 cm along y, 4 cm along x.
    randomize: {lo: [-0.02, -0.15, 0.0], hi: [0.02, 0.15, 0.0]}

  - name: trashcan
    description: Open bin, 22 cm wide, 28 cm high.
    fixture: true
    shape: {kind: cylinder, radius: 0.11, height: 0.28, hollow: true, wall: 0.005}
    position: [0.45, -0.25, 0.14]

  # A pedal bin's inner bucket stands on the pedal mechanism: its floor is
  # 4 cm above the table, so trash inside rests higher than trash on the table
  # (dis_z_trash_trashcan tells the two apart, as the goal needs).
  - name: trashcan_floor
    description: Raised inner floor of the bin.
    fixture: true
    shape: {kind: cylinder, radius: 0.104, height: 0.04}
    position: [0.45, -0.25, 0.025]

  - name: drop_off
    description: Mat where the lid is set aside.
    fixture: true
    shape: {kind: box, size: [0.28, 0.28, 0.004]}
    position: [0.45, 0.70, 0.002]

  - name: lid
    description: Trashcan lid with a 3 cm handle on top; rests on the rim when on the can.
    shape: {kind: cylinder, radius: 0.12, height: 0.02}
    position: [0.45, 0.70, 0.0145]
    grasp_width: 0.03

gripper:
  home: [0.30, 0.30, 0.30]
  max_speed: 0.25
  max_acceleration: 1.0
  position_tolerance: 0.002
  finger_axis: [0, 1, 0]
  stroke: 0.13
  min_gap: 0.0
  pad: 0.005
  finger_speed: 0.2
  grip_compliance: 0.004
  grasp_tolerance: 0.01
  reported_max_distance: 0.14
  wrist_offset: [0.0, 0.0, 0.09]
  reopen_on_loss: true

physics:
  gravity: 9.81
  fall_step: 0.01
  contact_resolution: 0.0005
  floor: -1.0
