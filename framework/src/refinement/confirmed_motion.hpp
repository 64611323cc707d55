// A guard the user confirmed for an action (magenta in Figure 8B): while that
// action keeps running, its own motion may carry the same feature further out
// the same way. That is the state the user already judged, so the range
// follows it without a new question (§4.3.4: the users asked the robot to go
// on by itself). Anything else (another action, another feature, the other
// side, a jump) asks again. Kernel-private.
#pragma once

#include <cmath>
#include <utility>
#include <vector>

#include "ilbert/behavior_tree.hpp"

namespace ilbert::refine {

class ConfirmedMotion {
 public:
  /// The user confirmed `action` on `feature`, failing above (up) or below.
  void confirm(int action, int feature, bool up) {
    if (action_ != action) {
      action_ = action;
      features_.clear();
    }
    features_.emplace_back(feature, up);
  }
  void clear() {
    action_ = -1;
    features_.clear();
  }
  int action() const { return action_; }

  /// The confirmed feature the tick `rep` failed on, or -1: only if the
  /// confirmed action was running until this tick, the feature moves with
  /// the robot (`moves`), failed on the confirmed side, and moved less than
  /// Alg. 3's margin since the last tick (`before`).
  template <class MovesWithRobot>
  int followed(const TickReport& rep, int was_running, const BehaviorTree& tree,
               const std::vector<double>& values, const std::vector<double>& before,
               MovesWithRobot moves, double epsilon) const {
    if (action_ < 0 || was_running != action_ || rep.failed_condition < 0 ||
        rep.failed_context.role != ConditionRole::Pre || rep.failed_context.action != action_)
      return -1;
    const Condition& c = tree.node(rep.failed_condition).condition;
    const double v = values[c.feature];
    if (!moves(c.feature) || before.size() != values.size() ||
        !(std::abs(v - before[c.feature]) <= epsilon * std::abs(v)))
      return -1;
    for (const auto& [f, up] : features_)
      if (f == c.feature && (up ? v > c.range.hi : v < c.range.lo)) return f;
    return -1;
  }

 private:
  int action_ = -1;
  std::vector<std::pair<int, bool>> features_;  // feature, beyond the upper end
};

}  // namespace ilbert::refine
