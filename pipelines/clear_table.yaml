# yaml-language-server: $schema=../schemas/pipeline.schema.json
#
# Clear three objects of different shapes into one box, in any order: the
# demonstrations show three orders; reach, pick, place and drop are each
# declared once with an object role and learned as one model each
# (docs/tasks.md). Each object has its own place in the box (a marker of
# the world); G is planned in the order the first demonstration achieves it
# (goal_order: demonstrated), any order of the three reaches it.
ilbert: 1
task: clear_table
description: Put the block, the can and the ball into the box, in any order.
world: worlds/tabletop_clear.yaml

entities:
  objects: [block, can, ball, box, block_spot, can_spot, ball_spot]
  hand: [hand.wrist, hand.thumb, hand.index]

features:
  # Every condition feature is also the study's classifier input (`use: both`).
  - {name: dis_fingers, kind: distance, of: [hand.thumb, hand.index], tau: 0.01, use: both}
  - {name: "dis_hand_{object}", kind: distance, of: [hand.wrist, "{object}"],
     roles: {object: [block, can, ball]}, use: both}
  # Each object to its own place in the box: one skill's conditions read the
  # same over its bindings.
  - {name: "dis_xy_{object}_spot", kind: distance_xy, of: ["{object}", "{object}_spot"],
     roles: {object: [block, can, ball]}, use: both}
  - {name: "dis_z_{object}_spot", kind: distance_z, of: ["{object}", "{object}_spot"],
     roles: {object: [block, can, ball]}, use: both}
  - {name: block_in_box, kind: containment, of: [block, box], use: check}
  - {name: can_in_box, kind: containment, of: [can, box], use: check}
  - {name: ball_in_box, kind: containment, of: [ball, box], use: check}

actions:
  - name: reach
    roles: {object: [block, can, ball]}
    primitive: move_to
    params: {target: "{object}", offset: [0.0, 0.0, 0.01]}
    info: Move the open gripper to the {object}.
  - name: pick
    roles: {object: [block, can, ball]}
    primitive: grasp
    params: {target: "{object}", approach: true, offset: [0.0, 0.0, 0.01]}
    info: Close the gripper on the {object}.
  - name: place
    roles: {object: [block, can, ball]}
    primitive: move_to
    # 18 cm above the object's own place in the box (a marker of the world):
    # the held object clears the 8 cm rim, and the three lie side by side.
    params: {target: "{object}_spot", offset: [0.0, 0.0, 0.18]}
    info: Carry the {object} above the box.
  - name: drop
    roles: {object: [block, can, ball]}
    primitive: release
    params: {}
    info: Open the gripper so the {object} falls into the box.

stages:
  demos:
    plugin: synthetic_demos
    params:
      # Order free: each demonstration of a participant shows the next order.
      profile: any_order
      profiles:
        any_order: {sequence_choice: alternate}
      sequences:
        - name: block_can_ball
          actions: ["reach(object=block)", "pick(object=block)", "place(object=block)", "drop(object=block)", "reach(object=can)", "pick(object=can)", "place(object=can)", "drop(object=can)", "reach(object=ball)", "pick(object=ball)", "place(object=ball)", "drop(object=ball)"]
        - name: ball_block_can
          actions: ["reach(object=ball)", "pick(object=ball)", "place(object=ball)", "drop(object=ball)", "reach(object=block)", "pick(object=block)", "place(object=block)", "drop(object=block)", "reach(object=can)", "pick(object=can)", "place(object=can)", "drop(object=can)"]
        - name: can_ball_block
          actions: ["reach(object=can)", "pick(object=can)", "place(object=can)", "drop(object=can)", "reach(object=ball)", "pick(object=ball)", "place(object=ball)", "drop(object=ball)", "reach(object=block)", "pick(object=block)", "place(object=block)", "drop(object=block)"]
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
      profile: any_order
      # What a person at the table sees (Backend::facts, from poses only).
      expert:
        - {next: done, when: ["in:block:box", "in:can:box", "in:ball:box", "!held:block", "!held:can", "!held:ball"]}
        - {next: "drop(object=block)", when: ["held:block", "clear_over:block:box"]}
        - {next: "place(object=block)", when: ["held:block"]}
        - {next: "drop(object=can)", when: ["held:can", "clear_over:can:box"]}
        - {next: "place(object=can)", when: ["held:can"]}
        - {next: "drop(object=ball)", when: ["held:ball", "clear_over:ball:box"]}
        - {next: "place(object=ball)", when: ["held:ball"]}
        - {next: "pick(object=block)", when: ["!in:block:box", "near:hand:block"]}
        - {next: "pick(object=block)", when: ["!in:block:box", "above:hand:block"]}
        - {next: "pick(object=can)", when: ["!in:can:box", "near:hand:can"]}
        - {next: "pick(object=can)", when: ["!in:can:box", "above:hand:can"]}
        - {next: "pick(object=ball)", when: ["!in:ball:box", "near:hand:ball"]}
        - {next: "pick(object=ball)", when: ["!in:ball:box", "above:hand:ball"]}
        - {next: "reach(object=block)", when: ["!in:block:box"]}
        - {next: "reach(object=can)", when: ["!in:can:box"]}
        - {next: "reach(object=ball)", when: ["!in:ball:box"]}
      sequences:
        - ["reach(object=block)", "pick(object=block)", "place(object=block)", "drop(object=block)", "reach(object=can)", "pick(object=can)", "place(object=can)", "drop(object=can)", "reach(object=ball)", "pick(object=ball)", "place(object=ball)", "drop(object=ball)"]

demonstrations:
  participants: 1
  per_participant: 3

execution:
  tick_hz: 30
  max_ticks: 12000
  success:  # ground truth: all three inside the box (FCL containment)
    - {feature: block_in_box, range: [0.5, 1.5]}
    - {feature: can_in_box, range: [0.5, 1.5]}
    - {feature: ball_in_box, range: [0.5, 1.5]}

scenarios:
  - name: ball_outside_area
    description: >-
      The ball starts 12 cm beyond its demonstrated area.
    backend:
      start:
        ball: {position: [0.45, 0.62, 0.025], randomize: {lo: [0.0, 0.0, 0.0], hi: [0.0, 0.0, 0.0]}}

# The paper's study (§4.3) on this task: `ilbert eval study` (docs/study.md).
# The paper ran it on the trash task only, so there are no reference figures
# (no `paper:` block) and no reactivity or extension scenario: the task has no
# disturbance or unseen-start scenario, so Figures 10 and 11 are not run.
study:
  # The humanlike cohort as it ships: its `sequence_choice: first` shows
  # the first order (block, can, ball) in every demonstration; the task's
  # free order is the careful profile's (any_order), not changed here so
  # that `run --profile humanlike` stays as docs/tasks.md measured it.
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
