# yaml-language-server: $schema=../schemas/pipeline.schema.json
#
# The paper's task (§4.1): put the trash into the trashcan, setting the lid
# aside first if it is on the can. `ilbert run pipelines/trash_disposal.yaml`
# synthesises 3 demonstrations of one participant, learns the conditions
# (Alg. 1) and the tree (Alg. 2), executes it in the tabletop simulator and
# reports the ground-truth success check.
ilbert: 1
task: trash_disposal
description: Put the trash into the trashcan (paper §4.1).
world: worlds/tabletop_trash.yaml

entities:
  objects: [trash, trashcan, lid]
  hand: [hand.wrist, hand.thumb, hand.index]

# The six condition features of Table 3 (three of them also the
# classifier's), then the classifier's own (those of
# trash_disposal_classifier.yaml, for the study's segmenter) and the success
# check's.
features:
  - {name: dis_xy_trashcan_lid, kind: distance_xy, of: [trashcan, lid], says: "how far the lid is from the can, sideways"}
  - {name: dis_xy_trash_trashcan, kind: distance_xy, of: [trash, trashcan], says: "how far the trash is from the can, sideways"}
  - {name: dis_z_trash_trashcan, kind: distance_z, of: [trash, trashcan], says: "how high the trash is above the can"}
  - {name: dis_hand_trash, kind: distance, of: [hand.wrist, trash], use: both, says: "how far the hand is from the trash"}
  # tau(f) is unspecified for the finger distance in the paper (§3.2.1: 1.5 cm
  # for all other features). 5 mm: wider than the 5-frame-smoothed tracking
  # noise of the landmarks, far narrower than any grasp.
  - {name: dis_fingers, kind: distance, of: [hand.thumb, hand.index], tau: 0.005, use: both, says: "how wide the hand is open"}
  - {name: dis_hand_lid, kind: distance, of: [hand.wrist, lid], use: both, says: "how far the hand is from the lid"}
  - {name: dis_hand_trashcan, kind: distance, of: [hand.wrist, trashcan], use: classifier, says: "how far the hand is from the can"}
  - {name: dis_trash_trashcan, kind: distance, of: [trash, trashcan], use: classifier, says: "how far the trash is from the can"}
  - {name: dis_trash_lid, kind: distance, of: [trash, lid], use: classifier, says: "how far the trash is from the lid"}
  - {name: dis_trashcan_lid, kind: distance, of: [trashcan, lid], use: classifier, says: "how far the lid is from the can"}
  - {name: vel_trash, kind: velocity, of: [trash], use: classifier, says: "how fast the trash moves"}
  - {name: trash_in_trashcan, kind: containment, of: [trash, trashcan], use: check, says: "whether the trash is in the can"}

# The robot's eight high-level actions (§4.1), as tabletop primitives. The
# synthetic demonstrators perform the same ones (docs/simulator.md).
actions:
  - name: move_to_trash
    label: Move to the trash
    primitive: move_to
    params: {target: trash, offset: [0.0, 0.0, 0.02]}
    info: Move the open gripper to the trash, fingers around it.
  - name: grasp_trash
    label: Grasp the trash
    primitive: grasp
    # approach: the last centimetre down to the grasp point first, where the
    # tree's reactive fallback stopped Move-to-Trash (at its post-condition).
    params: {target: trash, approach: true, offset: [0.0, 0.0, 0.02]}
    info: Close the gripper on the trash.
  - name: move_to_trashcan
    label: Carry the trash over the can
    primitive: move_to
    # 35 cm above the can's centre: on the straight way there from anywhere in
    # the trash area the hanging trash clears the rim. A straight path keeps
    # every feature converging together, as the humans' reaches do.
    params: {target: trashcan, offset: [0.0, 0.0, 0.35]}
    info: Carry the trash above the trashcan opening.
  - name: release_trash
    label: Drop the trash into the can
    primitive: release
    params: {}
    info: Open the gripper so the trash drops into the trashcan.
  - name: move_to_lid
    label: Move to the lid
    primitive: move_to
    params: {target: lid, offset: [0.0, 0.0, 0.015]}
    info: Move the open gripper to the lid's handle.
  - name: grasp_lid
    label: Grasp the lid
    primitive: grasp
    params: {target: lid, approach: true, offset: [0.0, 0.0, 0.015]}
    info: Close the gripper on the lid's handle.
  - name: move_to_drop_off
    label: Carry the lid to the mat
    primitive: move_to
    params: {target: drop_off, offset: [0.0, 0.0, 0.08], arc: 0.08}
    info: Carry the lid above the drop-off mat.
  - name: release_lid
    label: Put the lid down on the mat
    primitive: release
    params: {}
    info: Open the gripper so the lid lies on the mat.

stages:
  # The task's two variants (the lid starts on the can in the second) and the
  # pilot study's task-specific profiles (docs/simulator.md).
  demos:
    plugin: synthetic_demos
    params:
      profile: careful
      sequences:
        - name: no_lid
          actions: [move_to_trash, grasp_trash, move_to_trashcan, release_trash]
        - name: lid_on_can
          setup: [{place_on: {entity: lid, on: trashcan}}]
          actions: [move_to_lid, grasp_lid, move_to_drop_off, release_lid,
                    move_to_trash, grasp_trash, move_to_trashcan, release_trash]
      profiles:
        lid_user: {sequence_choice: other}  # the 4 of 20 who used the lid
        hand_above_trash: {base: start_above}
  extractor: {plugin: pose_track_import}
  segmenter: {plugin: ground_truth_labels}
  # The learner's defaults: the same for every task (docs/tasks.md);
  # G's order comes from the dry run (docs/algorithms.md).
  learner: {plugin: ilbert_conditions}
  planner: {plugin: backchaining}
  backend: {plugin: sim_tabletop, params: {}}
  # The simulated user of the refinement dialogue (Figure 8B) reads the
  # simulator's ground truth: the first rule whose facts hold names the right
  # next action.
  teacher:
    plugin: simulated_teacher
    params:
      # What a person at the table sees (Backend::facts, from poses only):
      # the hand at or right above the trash calls for a grasp, the trash
      # held all over the can's opening for the release (docs/refinement.md).
      expert:
        - {next: done, when: ["in:trash:trashcan", "!held:trash"]}
        - {next: release_lid, when: ["held:lid", "over:lid:drop_off"]}
        - {next: move_to_drop_off, when: ["held:lid"]}
        - {next: grasp_lid, when: ["on:lid:trashcan", "near:hand:lid"]}
        - {next: grasp_lid, when: ["on:lid:trashcan", "above:hand:lid"]}
        - {next: move_to_lid, when: ["on:lid:trashcan"]}
        - {next: release_trash, when: ["held:trash", "clear_over:trash:trashcan"]}
        - {next: move_to_trashcan, when: ["held:trash"]}
        - {next: grasp_trash, when: ["near:hand:trash"]}
        - {next: grasp_trash, when: ["above:hand:trash"]}
        - {next: move_to_trash, when: []}
      sequences:
        - [move_to_lid, grasp_lid, move_to_drop_off, release_lid, move_to_trash, grasp_trash, move_to_trashcan, release_trash]
        - [move_to_trash, grasp_trash, move_to_trashcan, release_trash]
      # The participant of §4.3.3 who mixed these two up (confusion_rate > 0).
      confusion_pairs: [[move_to_trash, move_to_trashcan]]

demonstrations:
  participants: 1
  per_participant: 3

execution:
  tick_hz: 30
  max_ticks: 6000
  success:  # ground truth after execution: the trash is inside the can (FCL)
    - {feature: trash_in_trashcan, range: [0.5, 1.5]}

# Deviations of a real robot and disturbances (sim_tabletop params merged
# over stages.backend.params). Their teacher-side handling is refinement's.
scenarios:
  - name: pregrasp_above
    description: >-
      Move-to-Trash stops at a pre-grasp pose 14 cm above the trash and
      Grasp-Trash descends from there, as the paper's robot did. Measured:
      Move-to-Trash's post-condition on dis_hand_trash fails ("Did it
      succeed?" yes: the post range is widened) in every first run. Not the
      paper's most frequent failure, its pre-condition on dis_hand_trash
      (§4.3.3): this robot's straight path to the pre-grasp pose never leaves
      the demonstrated range.
    backend:
      action_overrides:
        move_to_trash: {offset: [0.0, 0.0, 0.16]}
  - name: release_height
    description: >-
      The robot releases the trash 12 cm higher than the humans did:
      Move-to-Trashcan's post-condition on dis_z_trash_trashcan fails (§4.2).
    backend:
      action_overrides:
        move_to_trashcan: {offset: [0.0, 0.0, 0.47]}
  - name: trash_outside_area
    description: >-
      The trash lies 15 cm beyond the demonstrated area: Move-to-Trash's
      pre-condition on dis_xy_trash_trashcan fails (§3.3.1).
    backend:
      start:
        trash: {position: [0.45, 0.55, 0.05], randomize: {lo: [0.0, 0.0, 0.0], hi: [0.0, 0.0, 0.0]}}
  - name: lid_on_can
    description: >-
      The lid lies on the trashcan: a situation the no-lid demonstrations
      never showed; the tree has to grow from extra demonstrations (§4.3.6).
    backend:
      disturbances:
        - {kind: place_on, entity: lid, on: trashcan}
  - name: reactivity_drop
    description: >-
      The trash is taken out of the gripper 0.4 s into Move-to-Trashcan and
      put back where it started (Figure 10): the tree halts the move and
      runs Move-to-Trash again (§4.3.5).
    backend:
      disturbances:
        - {kind: take_grasped, during: move_to_trashcan, after_s: 0.4}

# The paper's study (§4.3) in simulation: `ilbert eval study` (docs/results.md).
study:
  # The simulated participants' profile (docs/simulator.md): people's hand
  # motion, not the robot's primitives.
  profile: humanlike
  demos_per_participant: 3
  # Tables 1-2 and Figure 7A: trained leave-one-participant-out on the
  # classifier features above; the paper's best model.
  segmenter: {plugin: opencv_ml_window, params: {classifier: svm_poly3}}
  # The participants as users who can be wrong (§4.3.3): each draws their
  # rates from these ranges (the error-prone cohort of docs/refinement.md);
  # their extra demonstrations are made with the study's profile.
  teacher_params:
    confusion_rate: [0, 0.3]
    wrong_success_rate: [0, 0.3]
    late_rate: [0, 0.5]
    info_rate: [0, 0.5]
    notice_rate: [0, 1]
  # The task's action set (§4.3.1): a tree without one of these is not built
  # (the paper's trees without Grasp-Trash were failures, §4.3.2).
  actions: [move_to_trash, grasp_trash, move_to_trashcan, release_trash]
  # The robot observes through tracking like the demonstrations': the
  # humanlike profile's object jitter (humanlike.yaml, tracking.object).
  robot_observation_noise: 0.002
  # The fallback tree (§4.3.2) for a participant without one: learned from a
  # person who makes no mistake, the humanlike profile with its imperfection
  # rates 0 (the camera-like tracking stays), never the robot's primitives.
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
  # Table 2 (§4.3.1, `eval study --extended`): the paper added 20
  # demonstrations of the task without the lid and 22 with the lid on the can
  # at the start, shown with the hand wide open from a fixed start. Each group
  # has participant ids of its own (the demo source's prefix).
  extended:
    - description: the task without the lid, the hand wide open, from the fixed start
      participants: 10
      demos_per_participant: 2
      demo_params:
        participant_prefix: e
        humanlike: {participant: {marginal_opening: false, start_above_first_target: false}}
    - description: the lid on the can at the start, set aside first (a start state Table 1 never shows)
      participants: 11
      demos_per_participant: 2
      demo_params:
        participant_prefix: l
        humanlike:
          participant: {sequence_choice: other, marginal_opening: false, start_above_first_target: false}
  # Figure 10 (§4.3.5): the trash taken out of the gripper while the refined
  # tree carries it, from start states the tree handles undisturbed.
  reactivity: {scenario: reactivity_drop, trials: 1}
  extension: {scenario: lid_on_can}
  # The paper's figures (Mayr et al., §4.3), of its 20 participants, printed
  # beside the measured ones (docs/study.md). Copied from the paper as data:
  # a task the paper did not study has no such block.
  paper:
    participants: 20
    # §4.3.2, Figure 7A.
    figure7a:
      segmentation_exact: 10     # correct action sequence in all three demonstrations
      bt_classifier_labels: 10
      bt_true_labels: 14         # from the manual labels
      first_run_own_tree: 10
      first_run_fallback: 10     # the other 10 ran the fallback tree, done
      task_done: 20              # both runs, with the user's help
    # §4.3.3, Table 4: changes per participant over the 9-10 learned trees.
    changes: {first_pre: 4.67, first_post: 1.89, second_pre: 1.78, second_post: 0.11}
    # Table 4's totals per action, each [first run, second run].
    table4:
      move_to_trash: {pre: [8, 6], post: [5, 0]}
      grasp_trash: {pre: [7, 3], post: [7, 0]}
      move_to_trashcan: {pre: [14, 2], post: [2, 1]}
      release_trash: {pre: [12, 0], post: [5, 0]}
      goal: {pre: [5, 5], post: [0, 0]}
    # Table 1 (pre-study, 22 folds), by opencv_ml_window's classifier names.
    table1:
      logistic_regression: {acc_train: 0.824, acc_test: 0.800, f1_train: 0.802, f1_test: 0.795, precision: 0.771, recall: 0.871}
      perceptron: {acc_train: 0.777, acc_test: 0.754, f1_train: 0.775, f1_test: 0.752, precision: 0.735, recall: 0.869}
      linear_svm: {acc_train: 0.839, acc_test: 0.812, f1_train: 0.811, f1_test: 0.803, precision: 0.779, recall: 0.877}
      svm_poly3: {acc_train: 0.913, acc_test: 0.849, f1_train: 0.894, f1_test: 0.856, precision: 0.843, recall: 0.897}
      knn: {acc_train: 0.985, acc_test: 0.751, f1_train: 0.971, f1_test: 0.841, precision: 0.833, recall: 0.864}
      decision_tree: {acc_train: 1.0, acc_test: 0.666, f1_train: 1.0, f1_test: 0.801, precision: 0.802, recall: 0.821}
      random_forest: {acc_train: 1.0, acc_test: 0.725, f1_train: 1.0, f1_test: 0.853, precision: 0.856, recall: 0.867}
      mlp: {acc_train: 0.951, acc_test: 0.797, f1_train: 0.937, f1_test: 0.853, precision: 0.845, recall: 0.883}
    # Table 2 (§4.3.1): the extended cohort.
    table2:
      cohort: >-
        20 demonstrations of the task without the lid and 22 with the lid
        placed on the trashcan at the start
      models:
        logistic_regression: {acc_train: 0.837, acc_test: 0.813, f1_train: 0.820, f1_test: 0.808, precision: 0.785, recall: 0.882}
        perceptron: {acc_train: 0.781, acc_test: 0.752, f1_train: 0.792, f1_test: 0.772, precision: 0.752, recall: 0.870}
        linear_svm: {acc_train: 0.849, acc_test: 0.824, f1_train: 0.828, f1_test: 0.818, precision: 0.796, recall: 0.885}
        svm_poly3: {acc_train: 0.916, acc_test: 0.853, f1_train: 0.900, f1_test: 0.863, precision: 0.850, recall: 0.901}
        knn: {acc_train: 0.982, acc_test: 0.766, f1_train: 0.967, f1_test: 0.843, precision: 0.835, recall: 0.867}
        decision_tree: {acc_train: 1.0, acc_test: 0.683, f1_train: 1.0, f1_test: 0.807, precision: 0.808, recall: 0.821}
        random_forest: {acc_train: 1.0, acc_test: 0.759, f1_train: 1.0, f1_test: 0.860, precision: 0.861, recall: 0.875}
        mlp: {acc_train: 0.952, acc_test: 0.813, f1_train: 0.941, f1_test: 0.863, precision: 0.856, recall: 0.887}
    reactivity: one run shown (Figure 10), done
    extension: one extension shown (Figure 11), done
