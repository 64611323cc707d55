# yaml-language-server: $schema=../schemas/pipeline.schema.json
#
# Sort two different objects into their own bins with one skill per step:
# reach, pick, place and drop are each declared once with an object role (and
# the bin for place and drop) and learned as one model over the bindings the
# demonstrations show (docs/tasks.md).
ilbert: 1
task: sort
description: Put the cube into bin A and the can into bin B.
world: worlds/tabletop_sort.yaml

entities:
  objects: [cube, can, bin_a, bin_b]
  hand: [hand.wrist, hand.thumb, hand.index]

features:
  # Every condition feature is also the study's classifier input (`use: both`).
  - {name: dis_fingers, kind: distance, of: [hand.thumb, hand.index], tau: 0.01, use: both}
  - {name: "dis_hand_{object}", kind: distance, of: [hand.wrist, "{object}"],
     roles: {object: [cube, can]}, use: both}
  - {name: "dis_xy_{object}_{bin}", kind: distance_xy, of: ["{object}", "{bin}"],
     roles: {object: [cube, can], bin: [bin_a, bin_b]}, use: both}
  - {name: "dis_z_{object}_{bin}", kind: distance_z, of: ["{object}", "{bin}"],
     roles: {object: [cube, can], bin: [bin_a, bin_b]}, use: both}
  - {name: cube_in_bin_a, kind: containment, of: [cube, bin_a], use: check}
  - {name: can_in_bin_b, kind: containment, of: [can, bin_b], use: check}

actions:
  - name: reach
    roles: {object: [cube, can]}
    primitive: move_to
    params: {target: "{object}", offset: [0.0, 0.0, 0.01]}
    info: Move the open gripper to the {object}.
  - name: pick
    roles: {object: [cube, can]}
    primitive: grasp
    params: {target: "{object}", approach: true, offset: [0.0, 0.0, 0.01]}
    info: Close the gripper on the {object}.
  - name: place
    roles: {object: [cube, can], bin: [bin_a, bin_b]}
    primitive: move_to
    # 16 cm above the bin's centre: the held object clears the 10 cm rim.
    params: {target: "{bin}", offset: [0.0, 0.0, 0.16]}
    info: Carry the {object} above {bin}.
  - name: drop
    roles: {object: [cube, can], bin: [bin_a, bin_b]}
    primitive: release
    params: {}
    info: Open the gripper so the {object} falls into {bin}.

stages:
  demos:
    plugin: synthetic_demos
    params:
      profile: careful
      sequences:
        - actions: ["reach(object=cube)", "pick(object=cube)", "place(object=cube,bin=bin_a)",
                    "drop(object=cube,bin=bin_a)", "reach(object=can)", "pick(object=can)",
                    "place(object=can,bin=bin_b)", "drop(object=can,bin=bin_b)"]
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
        - {next: done, when: ["in:cube:bin_a", "in:can:bin_b", "!held:can"]}
        - {next: "drop(object=can,bin=bin_b)", when: ["held:can", "clear_over:can:bin_b"]}
        - {next: "place(object=can,bin=bin_b)", when: ["held:can"]}
        - {next: "pick(object=can)", when: ["in:cube:bin_a", "near:hand:can"]}
        - {next: "pick(object=can)", when: ["in:cube:bin_a", "above:hand:can"]}
        - {next: "reach(object=can)", when: ["in:cube:bin_a"]}
        - {next: "drop(object=cube,bin=bin_a)", when: ["held:cube", "clear_over:cube:bin_a"]}
        - {next: "place(object=cube,bin=bin_a)", when: ["held:cube"]}
        - {next: "pick(object=cube)", when: ["near:hand:cube"]}
        - {next: "pick(object=cube)", when: ["above:hand:cube"]}
        - {next: "reach(object=cube)", when: []}
      sequences:
        - ["reach(object=cube)", "pick(object=cube)", "place(object=cube,bin=bin_a)",
           "drop(object=cube,bin=bin_a)", "reach(object=can)", "pick(object=can)",
           "place(object=can,bin=bin_b)", "drop(object=can,bin=bin_b)"]

demonstrations:
  participants: 1
  per_participant: 3

execution:
  tick_hz: 30
  max_ticks: 9000
  success:  # ground truth: each object inside its own bin (FCL containment)
    - {feature: cube_in_bin_a, range: [0.5, 1.5]}
    - {feature: can_in_bin_b, range: [0.5, 1.5]}

scenarios:
  - name: can_outside_area
    description: >-
      The can starts 12 cm beyond its demonstrated area.
    backend:
      start:
        can: {position: [0.45, 0.60, 0.04], randomize: {lo: [0.0, 0.0, 0.0], hi: [0.0, 0.0, 0.0]}}

# The paper's study (§4.3) on this task: `ilbert eval study` (docs/study.md).
# The paper ran it on the trash task only, so there are no reference figures
# (no `paper:` block) and no reactivity or extension scenario: the task has no
# disturbance or unseen-start scenario, so Figures 10 and 11 are not run.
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
  # The bindings the task shows (the others, e.g. the cube into bin B, are
  # no part of it).
  actions: ["reach(object=cube)", "pick(object=cube)", "place(object=cube,bin=bin_a)",
            "drop(object=cube,bin=bin_a)", "reach(object=can)", "pick(object=can)",
            "place(object=can,bin=bin_b)", "drop(object=can,bin=bin_b)"]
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
