// Algorithm 2 (paper §3.2.2). See backchaining.hpp and docs/algorithms.md.
#include "backchaining/backchaining.hpp"
#include "backchaining/self_simulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <tuple>

#include "ilbert/error.hpp"
#include "ilbert/planner.hpp"

namespace ilbert::backchain {

namespace {

std::string range_text(const Range& r) {
  std::ostringstream s;
  s << "[" << r.lo << ", " << r.hi << "]";
  return s.str();
}

// The condition on `feature` that the Fallback `x` achieves, if its first
// child (the post side) has one inside `r`.
bool achieves(const BehaviorTree& t, NodeId x, int feature, const Range& r) {
  const BtNode& n = t.node(x);
  if (n.kind != NodeKind::ReactiveFallback || n.children.empty()) return false;
  std::vector<NodeId> stack{n.children.front()};
  while (!stack.empty()) {
    const BtNode& c = t.node(stack.back());
    stack.pop_back();
    if (c.kind == NodeKind::RangeCondition && c.condition.feature == feature &&
        inside(c.condition.range, r))
      return true;
    for (NodeId k : c.children) stack.push_back(k);
  }
  return false;
}

// Every demonstration that shows both actions shows `a` (first) before `b`
// (first), and one does.
bool shown_before(const TaskModel& m, const std::string& a, const std::string& b) {
  bool any = false;
  for (const auto& seq : m.sequences) {
    const auto ia = std::find(seq.begin(), seq.end(), a);
    const auto ib = std::find(seq.begin(), seq.end(), b);
    if (ia == seq.end() || ib == seq.end()) continue;
    if (ib < ia) return false;
    any = true;
  }
  return any;
}

std::string guard_owner(const BehaviorTree& t, NodeId guard) {
  const BtNode& n = t.node(guard);
  const BtNode& last = t.node(n.children.back());
  return last.kind == NodeKind::Action ? "the pre-condition of " + last.action_name : "the goal";
}

}  // namespace

Backchainer::Backchainer(PlannerParams params) : params_(params) {}

Status Backchainer::simulate(const BehaviorTree& tree, const TaskModel& model,
                             const ConditionSet& start) const {
  const auto parents = tree.parents();
  Sim sim(tree, model, parents, start);
  return sim.eval(tree.root);
}

NodeId Backchainer::make_subtree(BehaviorTree& t, const TaskModel& m, int action,
                                 const Condition& target, NodeId guard) const {
  const ActionModel& a = m.actions.at(static_cast<std::size_t>(action));
  auto condition_node = [&](const Condition& c) {
    return t.add_condition(c, m.features.at(static_cast<std::size_t>(c.feature)));
  };
  // The post side: the action's post-conditions that the guard it serves
  // needs (Figure 6A), i.e. those inside the guard's condition on the same
  // feature. Side effects the guard does not ask for (or contradicts) stay
  // out, so a later action undoing them does not make this one run again.
  std::vector<Condition> left{target};
  if (params_.post_conditions_left) {
    left.clear();
    for (const auto& c : a.post) {
      bool needed = c.feature == target.feature;
      for (NodeId k : t.node(guard).children) {
        const BtNode& g = t.node(k);
        if (g.kind == NodeKind::RangeCondition && g.condition.feature == c.feature &&
            inside(c.range, g.condition.range))
          needed = true;
      }
      if (needed) left.push_back(c);
    }
    // And what the action keeps that the guard needs: its pre-conditions
    // on features it does not change hold after it too. Without them a
    // post side is met in passing by another action (the fingers opening
    // from one object's width pass the next object's: the grasp of the next
    // object would count as done while the first one is being dropped).
    // Only for a selected F_pre(a): with the paper's F_pre = F a
    // pre-condition is a snapshot of every feature, not what a relies on,
    // and the post side would re-run a whenever anything else moved.
    // Checked with the guard's range, not a's: the guarded action moves the
    // feature on its way (the trash lifted off the table), and a's done
    // side must not turn false under it, or the tick falls back into a's
    // pre-condition that no longer holds (a finished chain re-entered).
    // For the goal, whose check no action runs after, any kept range the
    // goal's overlaps counts, checked with the hull of the two: the drop of
    // the ball is done with the ball where the drop keeps it (near its spot),
    // not whenever the hand passes at a drop's distance from the ball on its
    // way to the ball; the hull still holds wherever the goal does, so a
    // reached goal never re-runs the drop.
    const bool selected = a.pre.size() < m.features.size();
    const bool for_goal = t.node(t.node(guard).children.back()).kind != NodeKind::Action;
    for (const auto& c : a.pre) {
      if (!selected) break;
      if (find_condition(a.post, c.feature)) continue;
      for (NodeId k : t.node(guard).children) {
        const BtNode& g = t.node(k);
        if (g.kind != NodeKind::RangeCondition || g.condition.feature != c.feature) continue;
        if (inside(c.range, g.condition.range)) {
          left.push_back(Condition{c.feature, g.condition.range});
          break;
        }
        if (for_goal && c.range.overlaps(g.condition.range)) {
          left.push_back(Condition{c.feature, hull(c.range, g.condition.range)});
          break;
        }
      }
    }
  }
  NodeId left_node;
  if (left.size() > 1) {
    std::vector<NodeId> posts;
    for (const auto& c : left) posts.push_back(condition_node(c));
    left_node = t.add_control(NodeKind::Sequence, posts, a.name + "_done");
  } else {
    left_node = condition_node(left.front());
  }
  std::vector<NodeId> pre;
  // The guard admits the whole way from pre- to post-condition on the
  // features the action changes (guard_range, docs/algorithms.md).
  for (const auto& c : a.pre)
    pre.push_back(condition_node(Condition{c.feature, guard_range(a, c)}));
  pre.push_back(t.add_action(action, a.name));
  const NodeId g = t.add_control(NodeKind::ReactiveSequence, pre, a.name + "_pre");
  return t.add_control(NodeKind::ReactiveFallback, {left_node, g}, a.name);
}

NodeId achievers_of(BehaviorTree& t, NodeId guard) {
  const auto parents = t.parents();
  const NodeId p = parents[static_cast<std::size_t>(guard)];
  if (p >= 0 && t.node(p).kind == NodeKind::Sequence && t.node(p).children.back() == guard)
    return p;
  const NodeId s = t.add_control(NodeKind::Sequence, {guard});
  if (p < 0) {
    t.root = s;
  } else {
    for (NodeId& c : t.node(p).children)
      if (c == guard) c = s;
  }
  return s;
}

// Moves `y` out of its sequence into the next sequence up, in front of the
// subtree there that holds y's old place; a place already tried is skipped
// and the next level up is taken. False at the root.
bool Backchainer::move_up(BehaviorTree& t, NodeId y) {
  const auto parents = t.parents();
  const NodeId from = parents[static_cast<std::size_t>(y)];
  NodeId child = from;
  for (NodeId up = parents[static_cast<std::size_t>(from)]; up >= 0;
       child = up, up = parents[static_cast<std::size_t>(up)]) {
    if (t.node(up).kind != NodeKind::Sequence) continue;
    if (std::find(moves_.begin(), moves_.end(), std::make_pair(y, child)) != moves_.end()) continue;
    auto& kids = t.node(from).children;
    kids.erase(std::find(kids.begin(), kids.end(), y));
    auto& upper = t.node(up).children;
    upper.insert(std::find(upper.begin(), upper.end(), child), y);
    moves_.emplace_back(y, child);
    ++stats_.conflicts_resolved;
    return true;
  }
  return false;
}

// A conflict (§3.2.3): an achiever X of the failed condition ran earlier in
// this tick, in the guard's achievers sequence or in one of the sequences
// that hold the guard further up, and the action B that last wrote the
// feature undid it. The conflicting subtree moves leftwards and upwards until
// the conflict is resolved (Safronov et al. 2020): one step per call, the
// self-simulation decides after each step whether another is needed.
bool Backchainer::resolve_conflict(BehaviorTree& t, const Failure& f, int feature,
                                   const Range& need, const std::string& what) {
  const auto parents = t.parents();
  auto parent = [&](NodeId id) { return parents[static_cast<std::size_t>(id)]; };
  NodeId seq = -1, on_path = -1, x = -1;
  for (NodeId c = f.guard; x < 0 && parent(c) >= 0; c = parent(c)) {
    const NodeId s = parent(c);
    if (t.node(s).kind != NodeKind::Sequence) continue;
    const auto& kids = t.node(s).children;
    const auto at = std::find(kids.begin(), kids.end(), c);
    const auto hit =
        std::find_if(kids.begin(), at, [&](NodeId k) { return achieves(t, k, feature, need); });
    if (hit != at) std::tie(seq, on_path, x) = std::make_tuple(s, c, *hit);
  }
  if (x < 0) return false;
  const NodeId breaker = f.writer[static_cast<std::size_t>(feature)];
  const std::string breaker_name = breaker >= 0 ? t.node(breaker).action_name : "?";
  NodeId y = breaker;
  while (y >= 0 && parent(y) != seq) y = parent(y);
  if (y < 0 || y == x)
    throw PlanningError("conflict on " + what + ": it is achieved by " + t.node(x).name +
                        " but undone by " + breaker_name + " outside the same sequence");
  if (y == on_path) {
    // B sits inside the subtree that holds the guard, so that subtree cannot
    // move: B's own subtree moves up, one level per step, until it is a
    // sibling of X (then the next step moves it left of X).
    NodeId sub = parent(breaker);
    while (sub >= 0 && !(t.node(sub).kind == NodeKind::ReactiveFallback && parent(sub) >= 0 &&
                         t.node(parent(sub)).kind == NodeKind::Sequence))
      sub = parent(sub);
    if (sub >= 0 && move_up(t, sub)) return true;
  } else {
    const bool tried_reverse =
        std::find(moves_.begin(), moves_.end(), std::make_pair(x, y)) != moves_.end();
    if (!tried_reverse) {
      auto& kids = t.node(seq).children;
      kids.erase(std::find(kids.begin(), kids.end(), y));
      kids.insert(std::find(kids.begin(), kids.end(), x), y);
      moves_.emplace_back(y, x);
      ++stats_.conflicts_resolved;
      return true;
    }
    // Left did not help (each undoes the other): up, level by level.
    if (move_up(t, y)) return true;
  }
  throw PlanningError("unresolvable conflict on " + what + ": " + t.node(x).name +
                      " achieves it, " + breaker_name +
                      " undoes it, and neither order nor moving up resolves it");
}

bool Backchainer::step(BehaviorTree& t, const TaskModel& m, const Failure& f) {
  // A copy: achievers_of and make_subtree add nodes, which moves the tree's
  // node storage (a reference here read freed memory).
  const BtNode cn = t.node(f.condition);
  const int feature = cn.condition.feature;
  const Range need = cn.condition.range;
  const std::string what =
      "'" + cn.feature + "' in " + range_text(need) + " (" + guard_owner(t, f.guard) + ")";
  const auto parents = t.parents();
  if (resolve_conflict(t, f, feature, need, what)) return true;

  // Expand: an action whose post-condition satisfies the failed condition.
  // Actions whose subtree already encloses the guard are excluded (no
  // action may need itself).
  std::vector<int> enclosing;
  for (NodeId a = f.guard; a >= 0; a = parents[static_cast<std::size_t>(a)]) {
    const BtNode& n = t.node(a);
    if (is_seq(n.kind) && !n.children.empty() && t.node(n.children.back()).kind == NodeKind::Action)
      enclosing.push_back(t.node(n.children.back()).action);
  }
  const BtNode& last = t.node(t.node(f.guard).children.back());
  const std::string next = last.kind == NodeKind::Action ? last.action_name : std::string();
  const NodeId writer_node = f.writer[static_cast<std::size_t>(feature)];
  const std::string last_writer = writer_node >= 0 ? t.node(writer_node).action_name : "";
  std::vector<std::pair<int, int>> ranked;  // (rank, action)
  for (int a = 0; a < static_cast<int>(m.actions.size()); ++a) {
    const Condition* post = find_condition(m.actions[static_cast<std::size_t>(a)].post, feature);
    if (!post || !inside(post->range, need)) continue;
    if (std::find(enclosing.begin(), enclosing.end(), a) != enclosing.end()) continue;
    if (std::find(excluded_.begin(), excluded_.end(), a) != excluded_.end()) continue;
    // First of all the action a demonstration shows setting the feature
    // next after the one that set it last in this simulation (the drop of
    // the object just grasped, not another object's drop, though both open
    // the hand). Then what the demonstrations showed right before (or, for
    // the goal, as the last action), then anything shown earlier, then the
    // rest.
    const std::string& name = m.actions[static_cast<std::size_t>(a)].name;
    int rank = 3;
    for (const auto& seq : m.sequences) {
      for (std::size_t i = 0; !last_writer.empty() && i < seq.size(); ++i) {
        if (seq[i] != last_writer) continue;
        for (std::size_t j = i + 1; j < seq.size(); ++j) {
          const ActionModel* w = m.find_action(seq[j]);
          if (!w || !find_condition(w->post, feature)) continue;
          if (seq[j] == name) rank = 0;
          break;
        }
      }
      for (std::size_t i = 0; i < seq.size(); ++i) {
        if (seq[i] != name) continue;
        const bool right_before =
            next.empty() ? i + 1 == seq.size() : i + 1 < seq.size() && seq[i + 1] == next;
        if (right_before) rank = std::min(rank, 1);
        if (!next.empty() &&
            std::find(seq.begin() + static_cast<long>(i), seq.end(), next) != seq.end())
          rank = std::min(rank, 2);
      }
    }
    // Past the next writer, what the achiever has to do with the action it
    // serves comes first: the features both are conditioned on, the failed
    // one aside (the grasp of the ball for the ball's place, not the
    // block's, though both close the hand). What the demonstrations showed
    // before the action is no guide where the tree handles the objects in
    // another order than they did.
    // Not an achiever that needs what the served action brings about (the
    // release of C for the move to C, though both are about C): it runs
    // after that action, not before.
    int shared = 0;
    const ActionModel* served = last.kind == NodeKind::Action
                                    ? &m.actions.at(static_cast<std::size_t>(last.action))
                                    : nullptr;
    const ActionModel& cand = m.actions[static_cast<std::size_t>(a)];
    // What it brings about, the failed feature aside (the hand at C after
    // the move to C), unless the demonstrations show the candidate before
    // it: the ball is on a surface after the drop, and the pick that needs
    // it is shown before the drop.
    const bool after_served = served &&
                              std::any_of(served->post.begin(), served->post.end(),
                                          [&](const Condition& c) {
                                            if (c.feature == feature) return false;
                                            const Condition* need =
                                                find_condition(cand.pre, c.feature);
                                            return need && need->range.overlaps(c.range);
                                          }) &&
                              !shown_before(m, cand.name, served->name);
    if (served && !after_served) {
      for (int g = 0; g < static_cast<int>(m.features.size()); ++g) {
        if (g == feature) continue;
        const bool in_served = find_condition(served->pre, g) || find_condition(served->post, g);
        const bool in_cand = find_condition(cand.pre, g) || find_condition(cand.post, g);
        shared += in_served && in_cand;
      }
    }
    ranked.emplace_back(rank == 0 ? -1000 : rank - 10 * shared, a);
  }
  if (ranked.empty()) {
    // Each changer with why it does not count where its range would.
    std::string changers;
    for (int a = 0; a < static_cast<int>(m.actions.size()); ++a) {
      const ActionModel& act = m.actions[static_cast<std::size_t>(a)];
      const Condition* c = find_condition(act.post, feature);
      if (!c) continue;
      std::string why;
      if (inside(c->range, need)) {
        if (std::find(enclosing.begin(), enclosing.end(), a) != enclosing.end())
          why = " (its subtree encloses this condition)";
        else if (std::find(excluded_.begin(), excluded_.end(), a) != excluded_.end())
          why = " (it runs after the grown part on this path)";
      }
      changers += (changers.empty() ? "" : ", ") + act.name + " -> " + range_text(c->range) + why;
    }
    const std::string why =
        "no action achieves " + what +
        (changers.empty() ? std::string(": no action changes '") + cn.feature + "'"
                          : "; post-conditions on it: " + changers);
    if (!params_.gaps || growing_ || no_gaps_) throw PlanningError(why);
    // A step the demonstrations do not show: the run asks for it.
    gaps_.push_back(f.condition);
    stats_.gaps.push_back(why);
    return true;
  }
  std::stable_sort(ranked.begin(), ranked.end());
  const int chosen = ranked.front().second;
  const NodeId seq = achievers_of(t, f.guard);
  const NodeId sub = make_subtree(t, m, chosen, cn.condition, f.guard);
  auto& kids = t.node(seq).children;
  // In front of the first achiever already there that every demonstration
  // showing both runs after this one (the reach before the grasp, though the
  // grasp's condition failed first), else last before the guard.
  auto at = kids.end() - 1;
  for (auto k = kids.begin(); k != kids.end() - 1; ++k) {
    const int other = subtree_action(t, *k);
    if (other >= 0 && other != chosen &&
        shown_before(m, m.actions[static_cast<std::size_t>(chosen)].name,
                     m.actions[static_cast<std::size_t>(other)].name)) {
      at = k;
      break;
    }
  }
  kids.insert(at, sub);
  ++stats_.expansions;
  return true;
}

void Backchainer::solve(BehaviorTree& t, NodeId top, const TaskModel& m,
                        const std::vector<ConditionSet>& starts) {
  (void)top;
  if (starts.empty()) throw PlanningError("no start states S(d) to simulate from");
  for (int iter = 0; iter <= params_.max_iterations; ++iter) {
    bool changed = false;
    for (std::size_t k = 0; k < starts.size(); ++k) {
      const auto parents = t.parents();
      Sim sim(t, m, parents, starts[k]);
      sim.gaps = &gaps_;
      ++stats_.simulations;
      if (sim.eval(t.root) == Status::Success) continue;
      const std::string from = "self-simulating from start state " + std::to_string(k + 1) +
                               " of " + std::to_string(starts.size());
      if (sim.failure.condition < 0)
        throw PlanningError("self-simulation failed without a failing condition (" + from + ")");
      try {
        changed = step(t, m, sim.failure);
      } catch (const PlanningError& e) {
        throw PlanningError(std::string(e.what()) + " (" + from + ")");
      }
      break;
    }
    if (!changed) return;
  }
  throw PlanningError("backchaining did not converge within " +
                      std::to_string(params_.max_iterations) + " expansions and moves");
}

BehaviorTree Backchainer::build(const TaskModel& model) {
  stats_ = {};
  moves_.clear();
  gaps_.clear();
  growing_ = false;
  if (model.goal.empty()) throw PlanningError("the goal G is empty: nothing to plan for");
  BehaviorTree t;
  std::vector<NodeId> goal;
  for (const auto& c : model.goal)
    goal.push_back(t.add_condition(c, model.features.at(static_cast<std::size_t>(c.feature))));
  const NodeId goal_check = t.add_control(NodeKind::ReactiveSequence, goal, "goal");
  std::vector<NodeId> root_children;
  if (params_.request_features) {
    BtNode rf;
    rf.kind = NodeKind::RequestFeatures;
    root_children.push_back(t.add(rf));
  }
  root_children.push_back(goal_check);
  t.root = t.add_control(NodeKind::Sequence, root_children, "root");
  solve(t, t.root, model, model.starts);
  make_robust(t, model, model.starts);
  if (params_.prune) prune(t, t.root, model, model.starts);
  for (const auto& start : model.starts) {
    const auto parents = t.parents();
    Sim sim(t, model, parents, start);
    sim.gaps = &gaps_;
    if (sim.eval(t.root) != Status::Success)
      throw LogicError("backchaining produced a tree that fails in self-simulation");
  }
  gaps_.clear();
  return t.compacted();
}

}  // namespace ilbert::backchain
