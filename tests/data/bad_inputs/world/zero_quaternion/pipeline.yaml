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
world: world.yaml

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
  # The simulated user of the refinement dialogue (Figure 8B) reads the
  # simulator's ground truth: the first rule whose facts hold names the right
  # next action.
  teacher:
    plugin: simulated_teacher
    params:
      expert:
        - {next: done, when: ["in:trash:trashcan", "!held:trash"]}
        - {next: release_lid, when: ["held:lid", "at:move_to_drop_off"]}
        - {next: move_to_drop_off, when: ["held:lid"]}
        - {next: grasp_lid, when: ["on:lid:trashcan", "at:move_to_lid"]}
        - {next: move_to_lid, when: ["on:lid:trashcan"]}
        - {next: release_trash, when: ["held:trash", "at:move_to_trashcan"]}
        - {next: move_to_trashcan, when: ["held:trash"]}
        - {next: grasp_trash, when: ["at:move_to_trash"]}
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
