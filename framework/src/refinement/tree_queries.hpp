// Questions the refinement engine asks of a tree and the current feature
// values, without running anything: where the next tick goes, which checks
// fail, which actions a subtree runs. Kernel-private.
#pragma once

#include <set>
#include <utility>
#include <vector>

#include "ilbert/action_model.hpp"
#include "ilbert/behavior_tree.hpp"
#include "ilbert/pipeline.hpp"

namespace ilbert::refine {

/// Where a tick from `values` goes: the action it would start and its node,
/// else the action whose guard fails and the failing guard; {-1, -1} if
/// neither (the root fails elsewhere or succeeds).
std::pair<int, NodeId> dry_target(const BehaviorTree& tree, const std::vector<double>& values);

/// Whether every RangeCondition under `node` (a post-condition check: one
/// condition or a sequence of them) holds.
bool checks_hold(const BehaviorTree& tree, NodeId node, const std::vector<double>& values);

/// The features of the RangeConditions under `node` that fail.
void failing_features(const BehaviorTree& tree, NodeId node, const std::vector<double>& values,
                      std::set<int>& out);

/// Whether a Fallback of `action` in the tree has a post-condition check
/// that holds for `values` (the tick skips the action there as done).
bool result_holds(const BehaviorTree& tree, int action, const std::vector<double>& values);

/// Whether the subtree at `node` (the whole tree for the root) runs `action`.
bool runs_action(const BehaviorTree& tree, NodeId node, int action);

/// Whether the robot's own motion during `action` moves feature f: the
/// action changes it (its post-condition), or f measures the hand.
bool moves_with_robot(const Pipeline& pipeline, const TaskModel& model, int action, int f);

}  // namespace ilbert::refine
