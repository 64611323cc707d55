# yaml-language-server: $schema=../schemas/pipeline.schema.json
#
# Stack three blocks into a tower, in order: B onto A, then C onto B (the
# Duplo tower of the backchaining papers). Declared in YAML only; nothing in
# C++ names it (docs/tasks.md walks through this file).
ilbert: 1
task: tower
description: Stack block B onto block A, then block C onto block B.
world: worlds/tabletop_tower.yaml

entities:
  objects: [block_a, block_b, block_c]
  hand: [hand.wrist, hand.thumb, hand.index]

features:
  # The finger distance changes by 8 cm on a grasp. 1 cm: the open hand
  # wobbles by 3 mm and its smoothed tracking noise adds 1 mm, so the trash
  # task's 5 mm leaves an open robot gripper at the edge (docs/tasks.md).
  # Every feature is also the study's classifier input (`use: both`): the
  # hand and block relations tell the actions apart as the trash task's do.
  - {name: dis_fingers, kind: distance, of: [hand.thumb, hand.index], tau: 0.01, use: both}
  - {name: dis_hand_b, kind: distance, of: [hand.wrist, block_b], use: both}
  - {name: dis_hand_c, kind: distance, of: [hand.wrist, block_c], use: both}
  - {name: dis_xy_b_a, kind: distance_xy, of: [block_b, block_a], use: both}
  - {name: dis_z_b_a, kind: distance_z, of: [block_b, block_a], use: both}
  - {name: dis_xy_c_b, kind: distance_xy, of: [block_c, block_b], use: both}
  - {name: dis_z_c_b, kind: distance_z, of: [block_c, block_b], use: both}

# Grasp 1 cm above a block's centre; carry it so that its bottom is 1 cm
# above the block below (B: 3 + 2.5 + 1 + 1 cm above A's centre; C: 2.5 + 2
# + 1 + 1 cm above B's), then let go.
actions:
  - {name: move_to_b, primitive: move_to, params: {target: block_b, offset: [0.0, 0.0, 0.01]},
     info: Move the open gripper to block B.}
  - {name: grasp_b, primitive: grasp, params: {target: block_b, approach: true, offset: [0.0, 0.0, 0.01]},
     info: Close the gripper on block B.}
  - {name: carry_b_onto_a, primitive: move_to, params: {target: block_a, offset: [0.0, 0.0, 0.075]},
     info: Carry block B just above block A.}
  - {name: release_b, primitive: release, params: {}, info: Open the gripper so B lands on A.}
  - {name: move_to_c, primitive: move_to, params: {target: block_c, offset: [0.0, 0.0, 0.01]},
     info: Move the open gripper to block C.}
  - {name: grasp_c, primitive: grasp, params: {target: block_c, approach: true, offset: [0.0, 0.0, 0.01]},
     info: Close the gripper on block C.}
  - {name: carry_c_onto_b, primitive: move_to, params: {target: block_b, offset: [0.0, 0.0, 0.065]},
     info: Carry block C just above block B.}
  - {name: release_c, primitive: release, params: {}, info: Open the gripper so C lands on B.}

stages:
  demos:
    plugin: synthetic_demos
    params:
      profile: careful
      sequences:
        - actions: [move_to_b, grasp_b, carry_b_onto_a, release_b,
                    move_to_c, grasp_c, carry_c_onto_b, release_c]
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
        - {next: done, when: ["on:block_c:block_b", "on:block_b:block_a", "!held:block_c"]}
        - {next: release_c, when: ["held:block_c", "over:block_c:block_b", "near:block_c:block_b"]}
        - {next: carry_c_onto_b, when: ["held:block_c"]}
        - {next: grasp_c, when: ["on:block_b:block_a", "near:hand:block_c"]}
        - {next: grasp_c, when: ["on:block_b:block_a", "above:hand:block_c"]}
        - {next: move_to_c, when: ["on:block_b:block_a"]}
        - {next: release_b, when: ["held:block_b", "over:block_b:block_a", "near:block_b:block_a"]}
        - {next: carry_b_onto_a, when: ["held:block_b"]}
        - {next: grasp_b, when: ["near:hand:block_b"]}
        - {next: grasp_b, when: ["above:hand:block_b"]}
        - {next: move_to_b, when: []}
      sequences:
        - [move_to_b, grasp_b, carry_b_onto_a, release_b, move_to_c, grasp_c, carry_c_onto_b, release_c]

demonstrations:
  participants: 1
  per_participant: 3

execution:
  tick_hz: 30
  max_ticks: 9000
  success:  # ground truth: B stands on A and C on B
    - {feature: dis_xy_b_a, range: [0.0, 0.015]}
    - {feature: dis_z_b_a, range: [0.05, 0.06]}
    - {feature: dis_xy_c_b, range: [0.0, 0.015]}
    - {feature: dis_z_c_b, range: [0.04, 0.05]}

scenarios:
  - name: b_outside_area
    description: >-
      Block B starts 12 cm beyond its demonstrated area: Move-to-B's
      pre-condition fails and the teacher widens it.
    backend:
      start:
        block_b: {position: [0.45, 0.27, 0.025], randomize: {lo: [0.0, 0.0, 0.0], hi: [0.0, 0.0, 0.0]}}

# The paper's study (§4.3) on this task: `ilbert eval study` (docs/study.md).
# The paper ran it on the trash task only, so there are no reference figures
# (no `paper:` block) and no reactivity or extension scenario: the tower has
# no disturbance or unseen-start scenario, so Figures 10 and 11 are not run.
study:
  profile: humanlike
  demos_per_participant: 3
  segmenter: {plugin: opencv_ml_window, params: {classifier: svm_poly3}}
  # Users who can be wrong, as in the trash study.
  teacher_params:
    confusion_rate: [0, 0.3]
    wrong_success_rate: [0, 0.3]
    late_rate: [0, 0.5]
    info_rate: [0, 0.5]
    notice_rate: [0, 1]
  actions: [move_to_b, grasp_b, carry_b_onto_a, release_b,
            move_to_c, grasp_c, carry_c_onto_b, release_c]
  # The fallback tree's demonstrator: the humanlike profile without its
  # imperfections (docs/study.md).
  fallback:
    profile: humanlike
    demo_params:
      humanlike:
        participant:
          pause_rate: 0
          hesitation_rate: 0
          overshoot_rate: 0
          regrasp_rate: 0
          missed_grasp_rate: 0
          start_above_first_target: false
          marginal_opening: false
