// The reactive BT runtime. Node semantics mirror BehaviorTree.CPP 4.x
// (src/controls/*.cpp there) so that an exported tree behaves the same:
// - Sequence/Fallback keep the index of their running child and resume there;
//   on completion they reset (halt) all children.
// - ReactiveSequence/ReactiveFallback tick from the first child every time;
//   when a child is RUNNING every other child is halted; a different child
//   becoming RUNNING while one is recorded as running is the BT.CPP error.
// - A stateful Action is started when Idle, updated when Running, and a
//   completed Action that was not reset returns its last status untouched.
// - The decorators follow src/decorators/*.cpp there, including what a tree
//   BT.CPP's factory creates does (it has a wake-up signal): Retry and
//   Repeat tick their child again within the same tick, except after a child
//   that was Idle and completed at once, where they return RUNNING and go on
//   at the next tick; SequenceWithMemory returns RUNNING after such a child
//   succeeds, keeps its place when a child fails and when it is halted.
// - Timeout counts ticks (the executor's tick_hz), see behavior_tree.hpp.
#include <cmath>
#include <string>

#include "ilbert/behavior_tree.hpp"
#include "ilbert/error.hpp"

namespace ilbert {

namespace {
bool resets_cursor_to_minus_one(NodeKind k) {
  return k == NodeKind::ReactiveSequence || k == NodeKind::ReactiveFallback ||
         k == NodeKind::Timeout;
}
}  // namespace

TreeExecutor::TreeExecutor(const BehaviorTree& tree, int feature_count, double tick_hz)
    : tree_(tree), tick_hz_(tick_hz) {
  if (!(tick_hz > 0) || !std::isfinite(tick_hz))
    throw LogicError("TreeExecutor: tick_hz must be positive, not " + std::to_string(tick_hz));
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
    c.param = n.param;
    // msec have passed at the k-th tick after the start when k / tick_hz >=
    // msec / 1000 (the epsilon keeps 500 ms at 20 Hz at 10 ticks, not 11);
    // msec 0 never times out, as in BT.CPP (no timer is started).
    if (n.kind == NodeKind::Timeout)
      c.param = n.param > 0
                    ? std::max(1L, static_cast<long>(std::ceil(
                                       static_cast<double>(n.param) * tick_hz / 1000.0 - 1e-9)))
                    : -1;
    if (resets_cursor_to_minus_one(n.kind)) cursor_[static_cast<std::size_t>(id)] = -1;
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
  report_.visited = 0;
  report_.failed_decorators.clear();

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
  // BT.CPP's SequenceWithMemory keeps its place when halted (its halt()).
  if (c.kind != NodeKind::SequenceWithMemory)
    cursor_[i] = resets_cursor_to_minus_one(c.kind) ? -1 : 0;
}

void TreeExecutor::halt_children_except(std::int32_t n, std::int32_t keep) {
  const Compiled& c = nodes_[static_cast<std::size_t>(n)];
  for (std::int32_t k = 0; k < c.child_count; ++k)
    if (k != keep) halt_node(child_ids_[static_cast<std::size_t>(c.first_child + k)]);
}

Status TreeExecutor::tick_node(std::int32_t n) {
  ++report_.visited;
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
    case NodeKind::ForceSuccess:
    case NodeKind::ForceFailure: {
      status_[i] = Status::Running;
      const Status s = tick_node(child[0]);
      if (s == Status::Running) {
        result = Status::Running;
      } else {
        halt_node(child[0]);
        result = c.kind == NodeKind::ForceSuccess ? Status::Success : Status::Failure;
      }
      break;
    }
    case NodeKind::RetryUntilSuccessful:
    case NodeKind::Repeat: {
      // Retry goes on after a failure, Repeat after a success; cursor_ counts
      // the attempts (cycles) so far.
      const bool retry = c.kind == NodeKind::RetryUntilSuccessful;
      const Status again = retry ? Status::Failure : Status::Success;
      status_[i] = Status::Running;
      long& count = cursor_[i];
      bool loop = count < c.param || c.param == -1;
      result = again;
      while (loop) {
        const Status prev = status_[static_cast<std::size_t>(child[0])];
        const Status s = tick_node(child[0]);
        if (s == Status::Running) {
          status_[i] = Status::Running;
          return Status::Running;
        }
        if (s != again) {  // Retry: a success; Repeat: a failure
          count = 0;
          halt_node(child[0]);
          status_[i] = s;
          return s;
        }
        ++count;
        loop = count < c.param || c.param == -1;
        halt_node(child[0]);
        if (prev == Status::Idle && loop) {  // BT.CPP yields here (its wake-up signal)
          status_[i] = Status::Running;
          return Status::Running;
        }
      }
      count = 0;
      result = retry ? Status::Failure : Status::Success;
      if (retry) report_.failed_decorators.push_back(n);
      break;
    }
    case NodeKind::Timeout: {
      long& started = cursor_[i];
      if (started < 0) started = report_.tick;
      status_[i] = Status::Running;
      const auto ch = static_cast<std::size_t>(child[0]);
      if (c.param > 0 && report_.tick - started >= c.param && status_[ch] == Status::Running) {
        // BT.CPP's timer halted the child between the ticks; this is the tick
        // at which the Timeout returns FAILURE there.
        halt_node(child[0]);
        started = -1;
        result = Status::Failure;
        report_.failed_decorators.push_back(n);
        break;
      }
      const Status s = tick_node(child[0]);
      if (s == Status::Running) {
        status_[i] = Status::Running;
        return Status::Running;
      }
      started = -1;
      halt_node(child[0]);
      result = s;
      break;
    }
    case NodeKind::SequenceWithMemory: {
      status_[i] = Status::Running;
      long& k = cursor_[i];
      result = Status::Success;
      while (k < c.child_count) {
        const Status prev = status_[static_cast<std::size_t>(child[k])];
        const Status s = tick_node(child[k]);
        if (s == Status::Running) {
          status_[i] = Status::Running;
          return Status::Running;
        }
        if (s == Status::Failure) {  // keeps its place: the failed child is ticked next time
          for (std::int32_t j = static_cast<std::int32_t>(k); j < c.child_count; ++j)
            halt_node(child[j]);
          status_[i] = Status::Failure;
          return Status::Failure;
        }
        ++k;
        if (prev == Status::Idle && k < c.child_count) {  // BT.CPP yields here
          status_[i] = Status::Running;
          return Status::Running;
        }
      }
      halt_children_except(n, -1);
      k = 0;
      break;
    }
    case NodeKind::Sequence:
    case NodeKind::Fallback: {
      // Sequence continues on Success and stops on Failure; Fallback the
      // other way round.
      const Status go_on = c.kind == NodeKind::Sequence ? Status::Success : Status::Failure;
      status_[i] = Status::Running;
      auto k = static_cast<std::int32_t>(cursor_[i]);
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
  if (options.tick_hz != executor.tick_hz())
    throw LogicError("run_tree: ticks at " + std::to_string(options.tick_hz) +
                     " Hz an executor made for " + std::to_string(executor.tick_hz()) +
                     " Hz (its Timeouts count ticks at that rate)");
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
