// A tree that stays RUNNING while two actions take turns (a livelock): one
// action's post-condition check fails by a hair while a later action runs,
// the tick goes back into the earlier action, its motion restores the check,
// the later action starts again and undoes it, and so on until max_ticks.
// The root never fails, so the failure rule of the tick loop never asks.
// This notices the cycle so that the engine can ask about the check that
// keeps sending the tick back (paper §3.3: a post-condition that sent the
// tick into an action already executed, blue in Figure 8B). Kernel-private.
#pragma once

#include <algorithm>
#include <deque>
#include <map>

#include "ilbert/behavior_tree.hpp"

namespace ilbert::refine {

class TakingTurns {
 public:
  /// A going back: the tick started `action` again while `from`, an action
  /// first started after it, was running (or ran last); `check` is the
  /// condition that failed in that tick, the one that sent the tick back.
  struct Return {
    long tick = 0;
    int action = -1, from = -1;
    NodeId check = -1;
    ConditionContext context;
    /// The condition that made the root fail in the ticks just before (a
    /// guard of `from` failing by a hair), if the tree failed on the way back.
    NodeId broke = -1;
  };

  /// `returns` goings back to the same action within `window` ticks, with no
  /// action started in between that had not run before, make a livelock.
  TakingTurns(long window, int returns) : window_(window), returns_(returns) {}

  /// After each tick: `rep` its report, `was_running` the action running
  /// before it. Returns true when the tick completed a livelock (then
  /// last() is the going back that did).
  bool tick(long tick, const TickReport& rep, int was_running) {
    const int a = rep.running_action;
    if (rep.status == Status::Failure) failed_ = rep.failed_condition;
    if (a < 0) return false;
    const int from = was_running >= 0 ? was_running : last_running_;
    last_running_ = a;
    const NodeId broke = failed_;
    failed_ = -1;
    if (a == was_running) return false;  // no start: the action goes on
    const auto first = first_start_.find(a);
    if (first == first_start_.end()) {
      // Progress: an action not run before since the last reset.
      first_start_[a] = order_++;
      returns_seen_.clear();
      pending_ = -1;  // a new action started: no livelock to ask about
      return false;
    }
    const auto other = first_start_.find(from);
    if (from < 0 || other == first_start_.end() || other->second < first->second) return false;
    returns_seen_.push_back(Return{tick, a, from, rep.failed_condition, rep.failed_context, broke});
    while (!returns_seen_.empty() && returns_seen_.front().tick < tick - window_)
      returns_seen_.pop_front();
    const auto n = std::count_if(returns_seen_.begin(), returns_seen_.end(),
                                 [&](const Return& r) { return r.action == a; });
    if (n < returns_) return false;
    // The root failed on the way back: the guard that failed is what breaks
    // the cycle. Ask when it fails next, in the state it fails in.
    pending_ = returns_seen_.back().broke;
    return true;
  }

  /// A failure tick of the guard a livelock was found to break on (see
  /// tick): to be asked about at once, without waiting for the tree to stay
  /// failed (it would not: the tick goes back at once).
  bool breaks(const TickReport& rep) const {
    return pending_ >= 0 && !returns_seen_.empty() && rep.status == Status::Failure &&
           rep.failed_condition == pending_;
  }

  const Return& last() const { return returns_seen_.back(); }
  /// How many goings back to last().action the window holds.
  int count() const {
    return static_cast<int>(
        std::count_if(returns_seen_.begin(), returns_seen_.end(),
                      [&](const Return& r) { return r.action == last().action; }));
  }

  /// After a change of the model (the tree was rebuilt): start afresh.
  void reset() {
    first_start_.clear();
    returns_seen_.clear();
    last_running_ = -1;
    order_ = 0;
    failed_ = pending_ = -1;
  }

 private:
  long window_;
  int returns_;
  std::map<int, long> first_start_;  // action -> order of its first start since reset
  std::deque<Return> returns_seen_;
  int last_running_ = -1;
  long order_ = 0;
  NodeId failed_ = -1;   // the condition the root last failed on since an action ran
  NodeId pending_ = -1;  // the breaking guard of a livelock found, to ask about
};

}  // namespace ilbert::refine
