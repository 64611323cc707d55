# yaml-language-server: $schema=../schemas/pipeline.schema.json
#
# The smallest pick-and-place task: one cube into one open box. Written from
# docs/tasks.md; the example a new task starts from.
ilbert: 1
task: pick_place
description: Put the cube into the box.
world: worlds/tabletop_pick_place.yaml

entities:
  objects: [cube, box]
  hand: [hand.wrist, hand.thumb, hand.index]

features:
  - {name: dis_fingers, kind: distance, of: [hand.thumb, hand.index], tau: 0.01}
  - {name: dis_hand_cube, kind: distance, of: [hand.wrist, cube]}
  - {name: dis_xy_cube_box, kind: distance_xy, of: [cube, box]}
  - {name: dis_z_cube_box, kind: distance_z, of: [cube, box]}
  - {name: cube_in_box, kind: containment, of: [cube, box], use: check}

actions:
  - {name: move_to_cube, primitive: move_to, params: {target: cube, offset: [0.0, 0.0, 0.01]},
     info: Move the open gripper to the cube.}
  - {name: grasp_cube, primitive: grasp, params: {target: cube, approach: true, offset: [0.0, 0.0, 0.01]},
     info: Close the gripper on the cube.}
  # 16 cm above the box's centre: the held cube clears the 10 cm rim.
  - {name: carry_to_box, primitive: move_to, params: {target: box, offset: [0.0, 0.0, 0.16]},
     info: Carry the cube above the box.}
  - {name: release_cube, primitive: release, params: {}, info: Open the gripper so the cube falls into the box.}

stages:
  demos:
    plugin: synthetic_demos
    params:
      profile: careful
      sequences:
        - actions: [move_to_cube, grasp_cube, carry_to_box, release_cube]
  extractor: {plugin: pose_track_import}
  segmenter: {plugin: ground_truth_labels}
  # The learner's defaults: the same for every task (docs/tasks.md);
  # G's order comes from the dry run (docs/algorithms.md).
  learner: {plugin: ilbert_conditions}
  planner: {plugin: backchaining}
  backend: {plugin: sim_tabletop, params: {}}
  teacher:
    plugin: simulated_teacher
    params:
      # What a person at the table sees (Backend::facts, from poses only).
      expert:
        - {next: done, when: ["in:cube:box", "!held:cube"]}
        - {next: release_cube, when: ["held:cube", "clear_over:cube:box"]}
        - {next: carry_to_box, when: ["held:cube"]}
        - {next: grasp_cube, when: ["near:hand:cube"]}
        - {next: grasp_cube, when: ["above:hand:cube"]}
        - {next: move_to_cube, when: []}
      sequences:
        - [move_to_cube, grasp_cube, carry_to_box, release_cube]

demonstrations:
  participants: 1
  per_participant: 3

execution:
  tick_hz: 30
  max_ticks: 9000
  success:  # ground truth: the cube inside the box (FCL containment)
    - {feature: cube_in_box, range: [0.5, 1.5]}

scenarios:
  - name: cube_outside_area
    description: >-
      The cube starts 12 cm beyond its demonstrated area: Move-to-Cube's
      pre-condition fails and the teacher widens it.
    backend:
      start:
        cube: {position: [0.45, 0.40, 0.025], randomize: {lo: [0.0, 0.0, 0.0], hi: [0.0, 0.0, 0.0]}}
