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

# The six condition features of Table 3, then the classifier's and the
# success check's.
features:
  - {name: dis_xy_trashcan_lid, kind: distance_xy, of: [trashcan, lid]}
  - {name: dis_xy_trash_trashcan, kind: distance_xy, of: [trash, trashcan]}
  - {name: dis_z_trash_trashcan, kind: distance_z, of: [trash, trashcan]}
  - {name: dis_hand_trash, kind: distance, of: [hand.wrist, trash]}
  # tau(f) is unspecified for the finger distance in the paper (§3.2.1: 1.5 cm
  # for all other features). 5 mm: wider than the 5-frame-smoothed tracking
  # noise of the landmarks, far narrower than any grasp.
  - {name: dis_fingers, kind: distance, of: [hand.thumb, hand.index], tau: 0.005}
  - {name: dis_hand_lid, kind: distance, of: [hand.wrist, lid]}
  - {name: vel_trash, kind: velocity, of: [trash], use: classifier}
  - {name: trash_in_trashcan, kind: containment, of: [trash, trashcan], use: check}

# The robot's eight high-level actions (§4.1), as tabletop primitives. The
# synthetic demonstrators perform the same ones (docs/simulator.md).
actions:
  - name: move_to_trash
    primitive: move_to
    params: {target: trash, offset: [0.0, 0.0, 0.02]}
    info: Move the open gripper to the trash, fingers around it.
  - name: grasp_trash
    primitive: grasp
    # approach: the last centimetre down to the grasp point first, where the
    # tree's reactive fallback stopped Move-to-Trash (at its post-condition).
    params: {target: trash, approach: true, offset: [0.0, 0.0, 0.02]}
    info: Close the gripper on the trash.
  - name: move_to_trashcan
    primitive: move_to
    # 35 cm above the can's centre: on the straight way there from anywhere in
    # the trash area the hanging trash clears the rim. A straight path keeps
    # every feature converging together, as the humans' reaches do.
    params: {target: trashcan, offset: [0.0, 0.0, 0.35]}
    info: Carry the trash above the trashcan opening.
  - name: release_trash
    primitive: release
    params: {}
    info: Open the gripper so the trash drops into the trashcan.
  - name: move_to_lid
    primitive: move_to
    params: {target: lid, offset: [0.0, 0.0, 0.015]}
    info: Move the open gripper to the lid's handle.
  - name: grasp_lid
    primitive: grasp
    params: {target: lid, approach: true, offset: [0.0, 0.0, 0.015]}
    info: Close the gripper on the lid's handle.
  - name: move_to_drop_off
    primitive: move_to
    params: {target: drop_off, offset: [0.0, 0.0, 0.08], arc: 0.08}
    info: Carry the lid above the drop-off mat.
  - name: release_lid
    primitive: release
    params: {}
    info: Open the gripper so the lid lies on the mat.

stages:
  demos: {plugin: synthetic_demos, params: {profile: careful}}
  extractor: {plugin: pose_track_import}
  segmenter: {plugin: ground_truth_labels}
  learner: {plugin: ilbert_conditions}
  planner: {plugin: backchaining}
  backend: {plugin: sim_tabletop, params: {}}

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
