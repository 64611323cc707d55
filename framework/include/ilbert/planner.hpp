// Planner plugins build a Behavior Tree from ActionModels (paper Alg. 2) and
// grow an existing tree at a failed condition (paper §3.3.3).
#pragma once

#include "ilbert/action_model.hpp"
#include "ilbert/behavior_tree.hpp"
#include "ilbert/plugin.hpp"

namespace ilbert {

/// No tree can be built: says which condition no action satisfies or which
/// conflict could not be resolved.
class PlanningError : public TaskError {
 public:
  using TaskError::TaskError;
  ~PlanningError() override;  // in the kernel, like every exception's vtable
};

class Planner : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::Planner;

  /// A tree that reaches model.goal from every model.starts. Throws
  /// PlanningError, never returns a partial tree.
  virtual BehaviorTree build(const TaskModel& model) = 0;

  /// Replaces the RangeCondition node `failed` by subtrees of `model`'s
  /// actions until it is satisfied, leaving every other node unchanged.
  virtual void grow(BehaviorTree& tree, NodeId failed, const TaskModel& model) = 0;
};

}  // namespace ilbert
