// The reactive BT runtime. Node semantics mirror BehaviorTree.CPP 4.x
// (src/controls/*.cpp there) so that an exported tree behaves the same:
// - Sequence/Fallback keep the index of their running child and resume there;
//   on completion they reset (halt) all children.
// - ReactiveSequence/ReactiveFallback tick from the first child every time;
//   when a child is RUNNING every other child is halted; a different child
//   becoming RUNNING while one is recorded as running is the BT.CPP error.
// - A stateful Action is started when Idle, updated when Running, and a
//   completed Action that was not reset returns its last status untouched.
#include <string>

#include "ilbert/behavior_tree.hpp"
#include "ilbert/error.hpp"

namespace ilbert {

TreeExecutor::TreeExecutor(const BehaviorTree& tree, int feature_count) : tree_(tree) {
  tree_.validate();
  contexts_ = classify_conditions(tree_);
  nodes_.resize(tree_.nodes.size());
  status_.assign(tree_.nodes.size(), Status::Idle);
  cursor_.assign(tree_.nodes.size(), 0);
  for (NodeId id = 0; id < tree_.size(); ++id) {
    const BtNode& n = tree_.node(id);
    Compiled& c = nodes_[static_cast<std::size_t>(id)];
    c.kind = n.kind;
    c.first_child = static_cast<std::int32_t>(child_ids_.size());
    c.child_count = static_cast<std::int32_t>(n.children.size());
    for (NodeId ch : n.children) child_ids_.push_back(ch);
    c.feature = n.condition.feature;
    c.action = n.action;
    c.lo = n.condition.range.lo;
    c.hi = n.condition.range.hi;
    if (n.kind == NodeKind::ReactiveSequence || n.kind == NodeKind::ReactiveFallback)
      cursor_[static_cast<std::size_t>(id)] = -1;
  }
  for (NodeId id : tree_.preorder()) {
    const BtNode& n = tree_.node(id);
    if (n.kind == NodeKind::RangeCondition &&
        (n.condition.feature < 0 || n.condition.feature >= feature_count))
      throw LogicError("RangeCondition node " + std::to_string(id) + " on '" + n.feature +
                       "' has feature index " + std::to_string(n.condition.feature) +
                       ", outside the " + std::to_string(feature_count) +
                       " features (bind the names first)");
    if (n.kind == NodeKind::Action && n.action < 0)
      throw LogicError("Action node " + std::to_string(id) + " '" + n.action_name +
                       "' has no action index (bind the names first)");
  }
}

Status TreeExecutor::status(NodeId id) const { return status_.at(static_cast<std::size_t>(id)); }

Status TreeExecutor::tick(const double* features, ActionRunner& runner) {
  features_ = features;
  runner_ = &runner;
  const long count = report_.tick + 1;
  report_.status = Status::Idle;
  report_.tick = count;
  report_.failed_condition = -1;
  report_.failed_context = ConditionContext{};
  report_.running_action = -1;
  report_.running_node = -1;
  report_.succeeded_action = -1;
  report_.succeeded_node = -1;
  report_.halted.clear();

  Status s = tick_node(tree_.root);
  if (s == Status::Success || s == Status::Failure) halt_node(tree_.root);  // tickOnce resets
  report_.status = s;
  if (report_.failed_condition >= 0)
    report_.failed_context = contexts_[static_cast<std::size_t>(report_.failed_condition)];
  return s;
}

void TreeExecutor::halt(ActionRunner& runner) {
  runner_ = &runner;
  if (tree_.root >= 0) halt_node(tree_.root);
  report_.running_action = -1;
  report_.running_node = -1;
}

void TreeExecutor::halt_node(std::int32_t n) {
  const auto i = static_cast<std::size_t>(n);
  if (status_[i] == Status::Idle) return;  // an Idle node has only Idle descendants
  const Compiled& c = nodes_[i];
  if (c.kind == NodeKind::Action) {
    if (status_[i] == Status::Running) {
      runner_->halt(c.action);
      report_.halted.push_back(n);
    }
  } else {
    for (std::int32_t k = 0; k < c.child_count; ++k)
      halt_node(child_ids_[static_cast<std::size_t>(c.first_child + k)]);
  }
  status_[i] = Status::Idle;
  cursor_[i] =
      (c.kind == NodeKind::ReactiveSequence || c.kind == NodeKind::ReactiveFallback) ? -1 : 0;
}

void TreeExecutor::halt_children_except(std::int32_t n, std::int32_t keep) {
  const Compiled& c = nodes_[static_cast<std::size_t>(n)];
  for (std::int32_t k = 0; k < c.child_count; ++k)
    if (k != keep) halt_node(child_ids_[static_cast<std::size_t>(c.first_child + k)]);
}

Status TreeExecutor::tick_node(std::int32_t n) {
  const auto i = static_cast<std::size_t>(n);
  const Compiled& c = nodes_[i];
  const std::int32_t* child = child_ids_.data() + c.first_child;
  Status result = Status::Failure;
  switch (c.kind) {
    case NodeKind::RangeCondition: {
      const double v = features_[c.feature];
      result = (v >= c.lo && v <= c.hi) ? Status::Success : Status::Failure;  // NaN fails
      if (result == Status::Failure) report_.failed_condition = n;
      break;
    }
    case NodeKind::RequestFeatures:
      result = Status::Success;
      break;
    case NodeKind::Action: {
      const Status prev = status_[i];
      if (prev == Status::Idle)
        result = runner_->start(c.action);
      else if (prev == Status::Running)
        result = runner_->update(c.action);
      else
        result = prev;
      if (result == Status::Idle)
        throw LogicError("action " + std::to_string(c.action) + " returned Idle");
      if (result == Status::Running) {
        report_.running_action = c.action;
        report_.running_node = n;
      } else if (result == Status::Success && prev != Status::Success) {
        report_.succeeded_action = c.action;
        report_.succeeded_node = n;
      }
      break;
    }
    case NodeKind::Inverter: {
      status_[i] = Status::Running;
      const Status s = tick_node(child[0]);
      if (s == Status::Running) {
        result = Status::Running;
      } else {
        halt_node(child[0]);
        result = s == Status::Success ? Status::Failure : Status::Success;
      }
      break;
    }
    case NodeKind::Sequence:
    case NodeKind::Fallback: {
      // Sequence continues on Success and stops on Failure; Fallback the
      // other way round.
      const Status go_on = c.kind == NodeKind::Sequence ? Status::Success : Status::Failure;
      status_[i] = Status::Running;
      std::int32_t k = cursor_[i];
      result = go_on;
      while (k < c.child_count) {
        const Status s = tick_node(child[k]);
        if (s == Status::Running) {
          cursor_[i] = k;
          status_[i] = Status::Running;
          return Status::Running;
        }
        if (s != go_on) {
          result = s;
          break;
        }
        ++k;
      }
      halt_children_except(n, -1);
      cursor_[i] = 0;
      break;
    }
    case NodeKind::ReactiveSequence:
    case NodeKind::ReactiveFallback: {
      const Status go_on = c.kind == NodeKind::ReactiveSequence ? Status::Success : Status::Failure;
      if (status_[i] == Status::Idle) cursor_[i] = -1;
      status_[i] = Status::Running;
      result = go_on;
      for (std::int32_t k = 0; k < c.child_count; ++k) {
        const Status s = tick_node(child[k]);
        if (s == Status::Running) {
          halt_children_except(n, k);
          if (cursor_[i] == -1) {
            cursor_[i] = k;
          } else if (strict_ && cursor_[i] != k) {
            throw LogicError(std::string("[") + node_kind_name(c.kind) +
                             "]: only a single child can return RUNNING (node " +
                             std::to_string(n) + ": child " + std::to_string(k) + " while child " +
                             std::to_string(cursor_[i]) +
                             " was running); BehaviorTree.CPP rejects this tree");
          }
          status_[i] = Status::Running;
          return Status::Running;
        }
        if (s != go_on) {
          result = s;
          break;
        }
      }
      halt_children_except(n, -1);
      break;
    }
  }
  status_[i] = result;
  return result;
}

RunResult run_tree(TreeExecutor& executor, ActionRunner& runner, int feature_count,
                   const std::function<void(double* features)>& observe,
                   const std::function<void(double dt)>& step, const RunOptions& options,
                   const std::function<void(const TickReport&)>& on_tick) {
  if (options.tick_hz <= 0) throw LogicError("run_tree: tick_hz must be positive");
  std::vector<double> features(static_cast<std::size_t>(feature_count), 0.0);
  const double dt = 1.0 / options.tick_hz;
  RunResult result;
  result.status = Status::Running;
  while (result.ticks < options.max_ticks) {
    observe(features.data());
    const Status s = executor.tick(features.data(), runner);
    ++result.ticks;
    if (on_tick) on_tick(executor.last_tick());
    if (s == Status::Success || (s == Status::Failure && options.stop_on_failure)) {
      result.status = s;
      return result;
    }
    step(dt);
  }
  executor.halt(runner);
  result.status = Status::Running;
  return result;
}

}  // namespace ilbert
