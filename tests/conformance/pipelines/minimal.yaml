# yaml-language-server: $schema=../../../schemas/pipeline.schema.json
# The smallest pipeline the conformance kit configures the generic in-tree
# plugins with: two entities, one feature, recorded demonstrations.
ilbert: 1
task: reach
description: Move the hand to a cube (fixture for the conformance kit).
entities:
  objects: [cube]
  hand: [hand.wrist]
features:
  - {name: dis_hand_cube, kind: distance, of: [hand.wrist, cube], smooth: 1}
actions:
  - {name: reach_cube, primitive: move_to, params: {target: cube}, info: Move the hand to the cube.}
stages:
  demos: {plugin: recorded_demos, params: {dir: recordings}}
  extractor: {plugin: pose_track_import}
  segmenter: {plugin: ground_truth_labels}
demonstrations:
  per_participant: 2
