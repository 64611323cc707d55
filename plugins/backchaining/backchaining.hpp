// The paper's Algorithm 2 (§3.2.2, adapted from Safronov et al. 2020):
// backchaining with continuous conditions, self-simulation from every start
// state S(d), conflict resolution by moving the conflicting subtree left and
// up, pruning. The tree shape is the one documented in behavior_tree.hpp
// (Figure 6A). Choices: docs/algorithms.md.
#pragma once

#include <string>
#include <vector>

#include "ilbert/action_model.hpp"
#include "ilbert/behavior_tree.hpp"

namespace ilbert::backchain {

struct PlannerParams {
  bool request_features = true;  // a RequestFeatures step first in the root (Figure 6A)
  /// The first child of an action's Fallback: its post-conditions that the
  /// guard it serves needs (Figure 6A, default) or only the condition it was
  /// added for (classic backchaining).
  bool post_conditions_left = true;
  bool prune = true;         // drop achievers that never run in any self-simulation
  int max_iterations = 500;  // expansions + conflict moves before giving up
  /// A condition no demonstrated action achieves (a step a person did not
  /// show: the hand already at the object) stays in the tree as a gap: the
  /// self-simulation takes it as met, the run fails there and asks for the
  /// missing step (Alg. 3's demonstration). false: an error at learn time.
  bool gaps = true;
};

struct PlanStats {
  int simulations = 0;
  int expansions = 0;
  int conflicts_resolved = 0;
  int pruned = 0;
  /// The gaps left (PlannerParams::gaps): one line per condition, saying why.
  std::vector<std::string> gaps;
};

/// Symbolic state of self-simulation: one range per feature (a box). A
/// condition holds when the whole range lies inside it.
using SymbolicState = std::vector<Range>;

class Backchainer {
 public:
  explicit Backchainer(PlannerParams params = {});

  /// A tree reaching model.goal from every model.starts. Action indices are
  /// indices into model.actions, feature indices into model.features.
  /// Throws PlanningError saying which condition no action satisfies, or
  /// which conflict could not be resolved.
  BehaviorTree build(const TaskModel& model);

  /// Grows `tree` at the RangeCondition `failed` (a pre-condition or goal
  /// condition) with the actions of `model` until the guard it belongs to
  /// (every condition of it that some action can achieve, the failed one
  /// included) is satisfied from every model.starts (the start states of the
  /// additional demonstrations, paper §3.3.3). Candidates are ranked by the
  /// demonstrations that lead into the guard's action; the actions whose
  /// subtrees enclose the guard are never planned again in front of it. Only the achievers sequence
  /// in front of the failed condition's guard changes (or is created); all other nodes keep their
  /// ids and content. Action indices come from model (pass the merged model whose action list the
  /// tree indexes). Throws PlanningError like build, and LogicError if `failed` is not a pre- or
  /// goal condition.
  void grow(BehaviorTree& tree, NodeId failed, const TaskModel& model);

  /// Self-simulation of `tree` from `start` with instantaneous actions that
  /// set their post-conditions: Success if the root succeeds.
  Status simulate(const BehaviorTree& tree, const TaskModel& model,
                  const ConditionSet& start) const;

  const PlanStats& stats() const { return stats_; }

 private:
  struct Failure;
  struct Sim;
  void solve(BehaviorTree& tree, NodeId top_guard, const TaskModel& model,
             const std::vector<ConditionSet>& starts);
  bool step(BehaviorTree& tree, const TaskModel& model, const Failure& failure);
  bool resolve_conflict(BehaviorTree& tree, const Failure& failure, int feature, const Range& need,
                        const std::string& what);
  bool move_up(BehaviorTree& tree, NodeId subtree);
  NodeId make_subtree(BehaviorTree& tree, const TaskModel& model, int action,
                      const Condition& target, NodeId guard) const;
  void prune(BehaviorTree& tree, NodeId top, const TaskModel& model,
             const std::vector<ConditionSet>& starts);
  void make_robust(BehaviorTree& tree, const TaskModel& model,
                   const std::vector<ConditionSet>& starts);

  PlannerParams params_;
  PlanStats stats_;
  std::vector<std::pair<NodeId, NodeId>> moves_;  // (moved, moved before) pairs tried
  std::vector<NodeId> gaps_;  // conditions the self-simulation takes as met (build only)
  bool growing_ = false;
  bool no_gaps_ = false;       // make_robust: no gap where a condition only may fail
  std::vector<int> excluded_;  // grow: actions enclosing the grown guard, never expanded again
};

/// Every reactive node of `tree` with a RUNNING-capable child (one holding
/// an Action) other than its last child: BT.CPP 4 throws on such trees
/// when two children run in turn. Empty for the planner's trees.
std::vector<NodeId> reactive_violations(const BehaviorTree& tree);

}  // namespace ilbert::backchain
