# yaml-language-server: $schema=../schemas/pipeline.schema.json
#
# The trash-disposal task (paper §4.1) with the paper's learned segmentation
# (§3.1, §4.3.1) instead of the manual labels: the opencv_ml_window segmenter
# (an SVM with a polynomial kernel of degree 3 over a window of 5 frames
# before and after, decoded by Viterbi; docs/segmentation.md) cuts each
# demonstration into actions. Otherwise the same as trash_disposal.yaml.
#
# The model file is trained on a seeded synthetic pilot-study cohort:
#   ilbert demos pipelines/trash_disposal_classifier.yaml --out cohort \
#     --participants 22 --seed 2024 --profile pilot
#   ilbert train-segmenter pipelines/trash_disposal_classifier.yaml \
#     --demos cohort --out pipelines/models/trash_disposal_svm_poly3.yml
ilbert: 1
task: trash_disposal
description: Put the trash into the trashcan (paper §4.1), segmented by the learned classifier (§3.1).
world: worlds/tabletop_trash.yaml

entities:
  objects: [trash, trashcan, lid]
  hand: [hand.wrist, hand.thumb, hand.index]

# The six condition features of Table 3, then the classifier's (§4.3.1: hand
# to trash, trashcan and lid, trash to trashcan and lid, trashcan to lid,
# thumb to index finger, trash velocity) and the success check's.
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
  demos:
    plugin: synthetic_demos
    params:
      profile: careful
      sequences:
        - {actions: [move_to_trash, grasp_trash, move_to_trashcan, release_trash]}
        - setup: [{place_on: {entity: lid, on: trashcan}}]
          actions: [move_to_lid, grasp_lid, move_to_drop_off, release_lid,
                    move_to_trash, grasp_trash, move_to_trashcan, release_trash]
  extractor: {plugin: pose_track_import}
  segmenter:
    plugin: opencv_ml_window
    params: {classifier: svm_poly3, model_file: models/trash_disposal_svm_poly3.yml}
  learner: {plugin: ilbert_conditions, params: {goal: last_action, pre_features: all, relevance: paper}}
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

demonstrations:
  participants: 1
  per_participant: 3

execution:
  tick_hz: 30
  max_ticks: 6000
  # Paper fidelity: the conditions as learned from the demonstrations alone,
  # no rehearsal of the robot's primitives (docs/algorithms.md).
  rehearse: false
  success:  # ground truth after execution: the trash is inside the can (FCL)
    - {feature: trash_in_trashcan, range: [0.5, 1.5]}

# Deviations of a real robot and disturbances (sim_tabletop params merged
# over stages.backend.params). Their teacher-side handling is refinement's.
scenarios:
  - name: pregrasp_above
    description: >-
      Move-to-Trash stops at a pre-grasp pose 14 cm above the trash and
      Grasp-Trash descends from there, as the paper's robot did; its most frequent
      pre-condition failure (dis_hand_trash, §4.3.3, Table 4).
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
