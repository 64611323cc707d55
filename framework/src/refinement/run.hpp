// One refined execution (Refiner::execute): the state shared by the tick
// loop (refiner.cpp) and the dialogue with the teacher (dialogue.cpp).
// Kernel-private.
#pragma once

#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "ilbert/features.hpp"
#include "ilbert/refinement.hpp"
#include "refinement/answer_log.hpp"
#include "refinement/confirmed_motion.hpp"
#include "refinement/taking_turns.hpp"
#include "session/backend_runner.hpp"

namespace ilbert {

struct Refiner::Run {
  static std::vector<std::string> names_of(const TaskModel& m) {
    std::vector<std::string> n;
    for (const auto& a : m.actions) n.push_back(a.name);
    return n;
  }

  Refiner& self;
  const ExecuteOptions& options;
  const Pipeline& pipeline;
  LearnedModel& model;
  PluginPtr<Backend> backend;
  std::unique_ptr<ExecutionWorld> world;
  std::unique_ptr<TreeExecutor> executor;
  std::unique_ptr<BackendRunner> runner;
  RefinementReport report;
  std::vector<double> values;
  /// Per feature, its last change from one tick to the next while an action
  /// ran (or was halted): which way the robot's motion was taking it.
  std::vector<double> motion;
  long tick = 0;

  Run(Refiner& r, const ExecuteOptions& o)
      : self(r), options(o), pipeline(r.session_.pipeline()), model(r.store_.model()) {
    for (const auto& name : model.model.features) {
      domains.emplace_back();
      for (const auto& f : pipeline.features)
        if (f.name == name) domains.back() = feature_domain(f, r.session_.world());
    }
  }

  std::vector<Range> domains;  // feature_domain per model feature: Alg. 3 stays inside

  /// What the user sees: the entities' poses and the facts computed from
  /// them; the backend itself (its primitives' goals) stays out of reach.
  TeacherContext teacher_context();

  std::vector<std::pair<std::string, std::string>>
      dialogue_so_far;  // of the failure being resolved

  /// Thrown out of a dialogue when the user took back an answer whose change
  /// is already undone: the tick loop ticks the model as it is now.
  struct Restart {};

  refine::AnswerLog answers;  // this run's, for the contradiction check
  long dialogue = 0;          // the current dialogue's number

  void note(RefinementRecord& rec, const std::string& q, const std::string& said);

  std::string info_of(const std::string& action) const;

  /// A late answer: the robot holds still for `seconds` while the world goes
  /// on (the clock counts against max_ticks), then looks again.
  void wait(double seconds);

  /// Undoes the change of `revision` in the store and the running tree.
  bool undo(long revision, RefinementRecord& rec);

  /// "My previous answer was wrong": its change is undone, or, given in
  /// this dialogue, the dialogue starts over; either way the tree is ticked
  /// again (Restart).
  void take_back_previous(RefinementRecord& rec);

  /// The user contradicts an earlier answer `e` with `s`: ask which stands.
  /// Returns true if the new one does (the earlier one's change is undone).
  bool new_answer_stands(const refine::Said& e, const refine::Said& s, RefinementRecord& rec);

  /// One question to the user, with what a person may do instead of
  /// answering: ask what the action does, take back their previous answer,
  /// answer late; an answer contradicting an earlier one is asked about.
  Answer ask(Question q, RefinementRecord& rec);

  RefinementRecord record(const std::string& failure, int action, const std::string& feature);

  /// Alg. 3 on the conditions of `set` that `chosen` picks and the current
  /// values violate, each change recorded; returns how many changed.
  /// `on_approach`: a condition the robot's last motion was bringing the
  /// value towards gets no margin on that side (margin_for).
  template <class Chosen>
  int adapt_where(ConditionSet& set, const std::string& action, const std::string& side,
                  RefinementRecord& rec, Chosen chosen, bool on_approach = false) {
    int changed = 0;
    for (auto& c : set) {
      if (!chosen(c)) continue;
      Range before = c.range;
      // A value the world's workspace makes implausible (a pose 25 m away
      // that the backend did not catch) never widens a range: adapt_range.
      if (adapt_range(c.range, values[c.feature],
                      on_approach ? margin_for(c) : self.options_.epsilon,
                      domains.at(static_cast<std::size_t>(c.feature)))) {
        rec.changes.push_back(
            RangeChange{action, side, model.model.features[c.feature], before, c.range});
        ++changed;
      }
    }
    return changed;
  }

  /// Alg. 3's epsilon for widening `c` to the current value, or 0 when the
  /// robot's last motion was bringing the value towards the range (an object
  /// carried towards a container when the user says "release now", or says
  /// the carry is done): the user accepted it at the value, not before, and
  /// a margin beyond it would let the same motion stop or switch earlier
  /// next time (the object let go over the rim).
  double margin_for(const Condition& c) const;

  /// Alg. 3 on every condition of `set` that the current values violate.
  void adapt_set(ConditionSet& set, const std::string& action, const std::string& side,
                 RefinementRecord& rec);

  /// Alg. 3 on x's post-conditions on the features whose RangeConditions
  /// under `check` (x's post-condition check in the tree) fail now.
  int adapt_failing_check(int x, NodeId check, RefinementRecord& rec, bool on_approach = false);

  /// The model as it was when the current dialogue began: a record's
  /// changes are the whole difference to it, so replaying the history
  /// reproduces the model exactly.
  TaskModel snapshot;

  static void diff_sets(const ConditionSet& was, const ConditionSet& now, const std::string& action,
                        const std::string& side, const std::vector<std::string>& features,
                        std::vector<RangeChange>& out);

  /// Alg. 3 on the pre-conditions of `action` whose guard fails now: the
  /// guard admits the post range too (guard_range), so a feature still on its
  /// way to the post range is not widened.
  void adapt_pre(int action, RefinementRecord& rec);

  /// Re-adapts adjacent actions (Alg. 1 loop), keeps the tree's ranges in
  /// step, records every range that differs from the snapshot and commits.
  void commit(RefinementRecord rec);

  void rebuild_executor();

  /// Figure 8B, blue (pre-condition failure, user says no): the tick went
  /// into the branch of an action x because x's post-condition check failed;
  /// that check "sent the tick the wrong way". Adapt it (Alg. 3) and tick
  /// again, until the tick reaches `wanted`. Only checks the tick actually
  /// took are touched: a post-condition elsewhere in the tree that happens to
  /// fail now says nothing about this state. Returns false if it cannot.
  bool backtrack_to(int wanted, RefinementRecord& rec);

  bool check_more_post(int wanted, RefinementRecord& rec);

  /// The action whose post-condition covers the failed feature's current
  /// value, else the one whose pre-condition fails on fewest features.
  int most_helpful(int failed_action, int feature);

  Question choose(const std::string& text, const std::string& suggestion);

  /// The named action is known but not in the tree (it was shown only in
  /// extra demonstrations the tree was grown from at another condition):
  /// grow the tree at the failed condition from the current state.
  bool grow_here(NodeId failed, RefinementRecord& rec);

  /// Green in Figure 8: show the missing actions, learn them, grow the tree
  /// at the failed condition (§3.3.3).
  bool extend(NodeId failed, int failed_action, RefinementRecord& rec);
  /// After a grow: the motions of the actions `extra` shows learned on from
  /// them, the replaced ones recorded in `rec` (undo restores them).
  void update_motions(const std::vector<Demonstration>& extra, RefinementRecord& rec);

  refine::ConfirmedMotion follow;  // see its header

  int followed_feature(const TickReport& rep, int was_running,
                       const std::vector<double>& before) const;

  /// Widens the followed guard; false if Alg. 3 changed nothing.
  bool follow_motion(int feature);

  /// The root failed with no action running: find out why and fix it.
  /// Returns false if nothing could be changed.
  bool resolve_failure(const TickReport& rep, int last_succeeded);

  /// The tree took turns between back.from and back.action (TakingTurns):
  /// ask about the action the tick keeps going back to and the check that
  /// sends it there. Returns false if nothing could be changed.
  bool resolve_livelock(const refine::TakingTurns::Return& back, int returns, double seconds);

  /// "The task is already finished": accept_as_goal, committed.
  bool finish_task(RefinementRecord& rec);

  /// The user named B as the action to run: route the tick to B by the
  /// post-conditions that sent it elsewhere (backtrack_to), else widen B's
  /// own pre-condition; committed. Returns false if nothing changed.
  bool send_tick_to(int b, RefinementRecord& rec);

  /// "B did not succeed": the record (no range changed) is committed and B
  /// runs once more outside the tree.
  bool run_again(int action, RefinementRecord& rec);

  refine::TakingTurns turns{0, 0};  // set by execute from RefineOptions
  /// Said before the failure's first question when the failure is the guard
  /// a livelock breaks on (TakingTurns::breaks).
  std::string livelock_note;
  /// The user's decorators that failed since the last dialogue (a tight
  /// Timeout, an exhausted Retry): named before the next dialogue's first
  /// question, and in the summary of a run that fails.
  DecoratorFailures decorators, all_decorators;
  std::string decorator_note;  // said before the next question asked

  /// "The task is finished": the checks at the top of the tree (the goal G
  /// and the post-conditions of the root's Fallbacks, Alg. 3) accept the
  /// current state, so the next tick ends in SUCCESS.
  bool accept_as_goal(RefinementRecord& rec);

  /// "No, it did not succeed": run the action again outside the tree.
  bool retry(int action);

  /// Exchanges that changed no range (a retry, a grow with known actions):
  /// how often each (failure, action, feature, answers) was given since the
  /// model's ranges last changed. The third time the dialogue escalates
  /// instead (a demonstration, then stopping with a message) so that one
  /// question never repeats without end (docs/refinement.md).
  std::map<std::string, int> repeats;
  std::string exchange_key(const RefinementRecord& rec) const;
  /// True if this exchange already changed nothing twice.
  bool repeated(const RefinementRecord& rec) const;
  /// A committed record: counts it if it changed no range or only brought
  /// the model back to ranges this run already had (a change its user then
  /// took back, made again), else clears.
  void count_exchange(const RefinementRecord& rec);
  /// The models (ranges and tree size) this run's changes led to.
  std::set<std::string> states_seen;
  /// Why the run stopped when escalation could not help (the report's failure).
  std::string stopped;
};

}  // namespace ilbert
