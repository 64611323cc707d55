// What the planner does to a planned tree: make it robust to conditions the
// start only partly covers, prune the achievers that never run, and grow it
// at a failed condition (paper §3.3.3). See docs/algorithms.md.
#include <algorithm>
#include <optional>
#include <string>

#include "backchaining/backchaining.hpp"
#include "backchaining/self_simulation.hpp"
#include "ilbert/error.hpp"
#include "ilbert/planner.hpp"

namespace ilbert::backchain {

// The optimistic self-simulation (Sim::optimistic) takes every condition the
// state box only partly covers as holding. The pessimistic plan of solve()
// runs the achiever of each such condition, and may meet a goal condition
// only as a side effect of one (the block placed inside the achiever of the
// open hand the can's reach needs): when the condition holds at run time
// (the robot's gripper opens wider than a person's hand), that achiever is
// skipped and nothing in the tree handles the goal condition. Each
// condition the optimistic simulation finds failing gets its achiever where
// it failed, and the pessimistic plan is solved again. A change that cannot
// be planned is undone: the tree is never worse than the pessimistic plan.
void Backchainer::make_robust(BehaviorTree& t, const TaskModel& m,
                              const std::vector<ConditionSet>& starts) {
  // Conditions whose achiever could not be planned: taken as met by the
  // optimistic simulation, so that the ones after them are found.
  std::vector<NodeId> unmet = gaps_;
  for (int iter = 0; iter < params_.max_iterations; ++iter) {
    std::optional<Failure> failure;
    for (const auto& start : starts) {
      const auto parents = t.parents();
      Sim sim(t, m, parents, start);
      sim.gaps = &unmet;
      sim.optimistic = true;
      ++stats_.simulations;
      if (sim.eval(t.root) == Status::Success || sim.failure.condition < 0) continue;
      failure = sim.failure;
      break;
    }
    if (!failure) return;
    const BehaviorTree before = t;
    const auto moves = moves_;
    const auto gaps = gaps_;
    const PlanStats stats = stats_;
    try {
      no_gaps_ = true;  // a step no action shows is asked for only where it surely fails
      const bool changed = step(t, m, *failure);
      no_gaps_ = false;
      if (!changed) throw PlanningError("no change");
      solve(t, t.root, m, starts);
    } catch (const PlanningError&) {
      no_gaps_ = false;
      t = before;
      moves_ = moves;
      gaps_ = gaps;
      stats_ = stats;
      unmet.push_back(failure->condition);
    }
  }
}

void Backchainer::prune(BehaviorTree& t, NodeId top, const TaskModel& m,
                        const std::vector<ConditionSet>& starts) {
  std::vector<char> entered(t.nodes.size(), 0);
  const auto parents = t.parents();
  // An achiever either simulation runs stays (make_robust).
  for (const auto& start : starts)
    for (const bool optimistic : {false, true}) {
      Sim sim(t, m, parents, start);
      sim.entered = &entered;
      sim.gaps = &gaps_;
      sim.optimistic = optimistic;
      sim.eval(t.root);
    }
  // Achievers (action subtrees in an achievers sequence) that never ran.
  std::vector<NodeId> order;
  std::vector<NodeId> stack{top};
  while (!stack.empty()) {
    const NodeId id = stack.back();
    stack.pop_back();
    order.push_back(id);
    for (NodeId c : t.node(id).children) stack.push_back(c);
  }
  for (NodeId id : order) {
    BtNode& n = t.node(id);
    if (n.kind != NodeKind::Sequence || n.children.empty() || !is_guard(t, n.children.back()))
      continue;
    auto& kids = n.children;
    const auto before = kids.size();
    kids.erase(std::remove_if(kids.begin(), kids.end() - 1,
                              [&](NodeId k) {
                                return t.node(k).kind == NodeKind::ReactiveFallback &&
                                       !entered[static_cast<std::size_t>(k)];
                              }),
               kids.end() - 1);
    stats_.pruned += static_cast<int>(before - kids.size());
  }
  // A sequence left with only its guard is the guard.
  const auto pp = t.parents();
  for (NodeId id : order) {
    BtNode& n = t.node(id);
    if (n.kind != NodeKind::Sequence || n.children.size() != 1 || !is_guard(t, n.children[0]))
      continue;
    const NodeId p = pp[static_cast<std::size_t>(id)];
    if (p < 0) continue;  // keep the root a sequence
    for (NodeId& c : t.node(p).children)
      if (c == id) c = n.children[0];
  }
}

void Backchainer::grow(BehaviorTree& tree, NodeId failed, const TaskModel& model) {
  stats_ = {};
  moves_.clear();
  gaps_.clear();
  growing_ = true;
  if (failed < 0 || failed >= tree.size() || tree.node(failed).kind != NodeKind::RangeCondition)
    throw LogicError("grow: node " + std::to_string(failed) + " is not a RangeCondition");
  const auto parents = tree.parents();
  const NodeId guard = parents[static_cast<std::size_t>(failed)];
  if (guard < 0 || !is_guard(tree, guard))
    throw LogicError("grow: node " + std::to_string(failed) +
                     " is not a pre-condition or goal condition");
  // The actions whose subtrees enclose the guard already run after the grown
  // part on this path: none of them may be planned again in front of it
  // (no action subtree twice on one path).
  excluded_.clear();
  for (NodeId a = guard; a >= 0; a = parents[static_cast<std::size_t>(a)]) {
    const BtNode& n = tree.node(a);
    if (is_seq(n.kind) && !n.children.empty() &&
        tree.node(n.children.back()).kind == NodeKind::Action)
      excluded_.push_back(tree.node(n.children.back()).action);
  }
  // Backchain locally towards the whole failed guard, not only the condition
  // that failed (§3.3.3: the new actions run "until the previously failed
  // pre-condition is satisfied", and the guard's action must then be able to
  // start): the guard's conditions and its action, so candidates are ranked
  // by what the extra demonstrations showed right before that action. A
  // condition of the guard that no admissible action achieves is left to the
  // runtime (the original tree checks it as before); the failed one must be
  // achievable.
  auto achievable = [&](const Condition& c) {
    for (int a = 0; a < static_cast<int>(model.actions.size()); ++a) {
      if (std::find(excluded_.begin(), excluded_.end(), a) != excluded_.end()) continue;
      const Condition* post =
          find_condition(model.actions[static_cast<std::size_t>(a)].post, c.feature);
      if (post && inside(post->range, c.range)) return true;
    }
    return false;
  };
  BehaviorTree local;
  std::vector<NodeId> target;
  for (NodeId c : tree.node(guard).children) {
    const BtNode& n = tree.node(c);
    if (n.kind == NodeKind::Action)
      target.push_back(local.add_action(n.action, n.action_name));
    else if (n.kind == NodeKind::RangeCondition && (c == failed || achievable(n.condition)))
      target.push_back(local.add_condition(n.condition, n.feature));
  }
  const NodeId check = local.add_control(NodeKind::ReactiveSequence, target, "target");
  local.root = local.add_control(NodeKind::Sequence, {check}, "grow");
  try {
    solve(local, local.root, model, model.starts);
  } catch (...) {
    excluded_.clear();
    throw;
  }
  excluded_.clear();
  if (params_.prune) prune(local, local.root, model, model.starts);
  // Copy the achievers into the tree in front of the guard.
  const NodeId seq = achievers_of(tree, guard);
  std::vector<NodeId> copied;
  const auto& achievers = local.node(local.root).children;
  for (std::size_t i = 0; i + 1 < achievers.size(); ++i) {
    BehaviorTree sub = local;
    sub.root = achievers[i];
    sub = sub.compacted();
    const NodeId offset = tree.size();
    for (BtNode n : sub.nodes) {
      for (NodeId& c : n.children) c += offset;
      tree.add(std::move(n));
    }
    copied.push_back(offset + sub.root);
  }
  auto& kids = tree.node(seq).children;
  kids.insert(kids.end() - 1, copied.begin(), copied.end());
}

std::vector<NodeId> reactive_violations(const BehaviorTree& tree) {
  std::vector<char> runs(tree.nodes.size(), 0);
  auto order = tree.preorder();
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const BtNode& n = tree.node(*it);
    bool r = n.kind == NodeKind::Action;
    for (NodeId c : n.children) r = r || runs[static_cast<std::size_t>(c)];
    runs[static_cast<std::size_t>(*it)] = r;
  }
  std::vector<NodeId> bad;
  for (NodeId id : order) {
    const BtNode& n = tree.node(id);
    if (n.kind != NodeKind::ReactiveSequence && n.kind != NodeKind::ReactiveFallback) continue;
    for (std::size_t i = 0; i + 1 < n.children.size(); ++i)
      if (runs[static_cast<std::size_t>(n.children[i])]) {
        bad.push_back(id);
        break;
      }
  }
  return bad;
}

}  // namespace ilbert::backchain
