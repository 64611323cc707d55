// The dry run after planning: the learned tree ticked without a teacher from
// every demonstration's start in a backend that can set up a state (the
// simulator, a robot's planning copy; Backend::reset_to). G is a set
// (Alg. 1), but backchaining fixes its conditions in order (Alg. 2); when
// the learned order's tree does not reach its goal in the dry runs, learning
// tries G's other natural orders and keeps the one whose tree does best,
// saying so (docs/algorithms.md, "The dry run"). A pipeline need not pick an
// order for its task.
#pragma once

#include <string>
#include <vector>

#include "ilbert/session.hpp"

namespace ilbert {

/// Ticks `model`'s tree from every demonstration's start (Backend::reset_to),
/// at most `max_ticks` each. `backend` has its actions bound. Counts the
/// tree's own SUCCESS, never the pipeline's ground-truth check.
DryRunReport dry_run(const LearnedModel& model, const std::vector<Demonstration>& demos,
                     const Pipeline& pipeline, const World* world, Backend& backend,
                     long max_ticks);

/// A named order of G's conditions.
struct GoalOrder {
  std::string name;  // "as learned", "world first", "as demonstrated"
  ConditionSet goal;
};

/// The orders worth trying, the learned one first: the objects' conditions
/// before the hand's (a feature with a hand operand is the hand's), and the
/// order in which the first demonstration reaches each condition for good.
/// Orders equal to an earlier one are left out.
std::vector<GoalOrder> goal_orders(const TaskModel& model, const std::vector<Demonstration>& demos,
                                   const Pipeline& pipeline);

}  // namespace ilbert
