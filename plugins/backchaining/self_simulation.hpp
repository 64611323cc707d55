// The planner's self-simulation (paper §3.2.2: one tick with instantaneous
// actions over a symbolic state) and the tree helpers both halves of the
// planner use: backchaining.cpp plans, prune_and_grow.cpp edits a planned
// tree. Internal to the plugin.
#pragma once

#include <algorithm>
#include <limits>
#include <vector>

#include "backchaining/backchaining.hpp"

namespace ilbert::backchain {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline bool inside(const Range& box, const Range& r) { return box.lo >= r.lo && box.hi <= r.hi; }

inline bool is_seq(NodeKind k) {
  return k == NodeKind::Sequence || k == NodeKind::ReactiveSequence;
}

// A guard: a sequence whose last child is an Action, or the goal check (a
// ReactiveSequence of conditions only, last child of the root sequence).
inline bool is_guard(const BehaviorTree& t, NodeId id) {
  const BtNode& n = t.node(id);
  if (!is_seq(n.kind) || n.children.empty()) return false;
  if (t.node(n.children.back()).kind == NodeKind::Action) return true;
  return n.kind == NodeKind::ReactiveSequence &&
         std::all_of(n.children.begin(), n.children.end(),
                     [&](NodeId c) { return t.node(c).kind == NodeKind::RangeCondition; });
}

// The achievers sequence in front of `guard`, created if missing.
NodeId achievers_of(BehaviorTree& t, NodeId guard);

struct Backchainer::Failure {
  NodeId condition = -1;
  NodeId guard = -1;
  std::vector<NodeId> writer;  // per feature: Action node that last set it
};

// One tick with instantaneous actions over a symbolic state.
struct Backchainer::Sim {
  const BehaviorTree& t;
  const TaskModel& m;
  const std::vector<NodeId>& parent;
  SymbolicState box;
  std::vector<NodeId> writer;
  std::vector<char>* entered = nullptr;       // Fallbacks whose second child was ticked
  const std::vector<NodeId>* gaps = nullptr;  // conditions taken as met
  // The state box is what the planner knows of the world, not the world: a
  // condition it only partly covers may hold at run time (the robot's open
  // gripper inside a reach's range that a person's start values straddle).
  // Pessimistic (false), such a condition fails and its achiever runs;
  // optimistic, it holds and the box narrows to it.
  bool optimistic = false;
  Failure failure;

  Sim(const BehaviorTree& tree, const TaskModel& model, const std::vector<NodeId>& parents,
      const ConditionSet& start)
      : t(tree), m(model), parent(parents) {
    box.assign(m.features.size(), Range{-kInf, kInf});
    writer.assign(m.features.size(), -1);
    for (const auto& c : start) box[static_cast<std::size_t>(c.feature)] = c.range;
  }

  Status eval(NodeId id) {
    const BtNode& n = t.node(id);
    switch (n.kind) {
      case NodeKind::RangeCondition: {
        const bool gap = gaps && std::find(gaps->begin(), gaps->end(), id) != gaps->end();
        Range& b = box[static_cast<std::size_t>(n.condition.feature)];
        bool ok = gap || inside(b, n.condition.range);
        if (!ok && optimistic && b.overlaps(n.condition.range)) {
          b = Range{std::max(b.lo, n.condition.range.lo), std::min(b.hi, n.condition.range.hi)};
          ok = true;
        }
        const NodeId p = parent[static_cast<std::size_t>(id)];
        if (!ok && failure.condition < 0 && p >= 0 && is_guard(t, p)) {
          failure.condition = id;
          failure.guard = p;
          failure.writer = writer;
        }
        return ok ? Status::Success : Status::Failure;
      }
      case NodeKind::RequestFeatures:
        return Status::Success;
      case NodeKind::Action: {
        const ActionModel& a = m.actions.at(static_cast<std::size_t>(n.action));
        for (const auto& c : a.post) {
          box[static_cast<std::size_t>(c.feature)] = c.range;
          writer[static_cast<std::size_t>(c.feature)] = id;
        }
        return Status::Success;
      }
      case NodeKind::Inverter:
        return eval(n.children[0]) == Status::Success ? Status::Failure : Status::Success;
      // A hand-edited tree's decorators (issue 19), with instantaneous actions.
      case NodeKind::ForceSuccess:
        eval(n.children[0]);
        return Status::Success;
      case NodeKind::ForceFailure:
        eval(n.children[0]);
        return Status::Failure;
      case NodeKind::RetryUntilSuccessful:
      case NodeKind::Repeat:
      case NodeKind::Timeout:
        return eval(n.children[0]);
      case NodeKind::Sequence:
      case NodeKind::SequenceWithMemory:
      case NodeKind::ReactiveSequence:
        for (NodeId c : n.children)
          if (eval(c) == Status::Failure) return Status::Failure;
        return Status::Success;
      case NodeKind::Fallback:
      case NodeKind::ReactiveFallback:
        for (std::size_t i = 0; i < n.children.size(); ++i) {
          if (i > 0 && entered) (*entered)[static_cast<std::size_t>(id)] = 1;
          if (eval(n.children[i]) == Status::Success) return Status::Success;
        }
        return Status::Failure;
    }
    return Status::Failure;
  }
};

}  // namespace ilbert::backchain
