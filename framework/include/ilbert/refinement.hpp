// Interactive refinement at run time (paper §3.3, Alg. 3, Figure 8).
//
// A Refiner ticks a learned tree on the backend like Session::execute, and
// when the tree gets stuck it asks a teacher and changes the model:
//   - a pre-condition fails (before or during an action): "I am trying to <a>
//     next. Right?" Yes: the most helpful action is suggested, the user
//     confirms or picks another, and its failed pre-conditions are widened
//     (Alg. 3). No: the user names the right action, the tree is backtracked
//     to the post-conditions that sent the tick the wrong way, and those are
//     adapted to the current values (Alg. 3).
//   - a post-condition is not met after an action returned SUCCESS: "Did <a>
//     succeed?" Yes: its post-condition is adapted; no: it is retried.
//   - an unseen state no shown action can resolve: the user demonstrates the
//     missing actions; their conditions are learned (Alg. 1) and the tree is
//     grown at the failed condition (§3.3.3); nothing else is rebuilt.
//   - a livelock (the tree RUNNING while the tick keeps going back to an
//     earlier action, RefineOptions::livelock_s): the condition that breaks
//     the cycle is asked about like the failures above.
// After every change the adjacent actions' conditions are re-adapted (Alg. 1
// loop) and the robot continues without asking (§4.3.4).
//
// Every confirmed change is appended to history.jsonl and flushed before the
// robot continues; the model folder is then rewritten atomically. ModelStore
// replays the history onto a folder that a crash left behind, so a kill -9 at
// any moment loses nothing that was confirmed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ilbert/session.hpp"
#include "ilbert/teacher.hpp"

namespace ilbert {

/// One range of the model that a refinement changed.
struct RangeChange {
  std::string action;  // empty for the goal
  std::string side;    // "pre", "post" or "goal"
  std::string feature;
  Range before, after;
};

/// One confirmed change: one line of history.jsonl.
struct RefinementRecord {
  long revision = 0;
  std::string failure;  // "pre_condition", "post_condition", "livelock", "unseen_state", "undo"
  std::string action;   // the action the failure concerns ("" = the goal)
  std::string failed_feature;
  std::string resolution;  // "widen_pre", "adapt_post", "backtrack_post", "grow", "undo"
  std::vector<std::pair<std::string, std::string>> dialogue;  // question, answer
  std::vector<std::string> feature_names;
  std::vector<double> feature_values;
  std::vector<RangeChange> changes;
  /// grow (and the undo of a grow): the actions added, the tree before and after.
  std::vector<ActionModel> added_actions;
  std::vector<std::vector<std::string>> added_sequences;
  std::vector<ConditionSet> added_starts;
  std::string tree_before_xml, tree_after_xml;
  /// The learned motions the change replaced or added (the extra
  /// demonstrations of a grow showed those actions), as they were and as
  /// they are: a motion in `motions_before` absent from `motions_after` is
  /// removed (the undo of one a grow added). Both empty: no motion changed.
  std::vector<LearnedMotion> motions_before, motions_after;
  std::string scenario;
  std::uint64_t seed = 0;
  long tick = 0;
  long undoes = -1;  // undo: the revision it reverts
  /// "imported": the FNV-1a hash of the bt.xml that came from outside (its
  /// tree is tree_after_xml, as ilbert writes it).
  std::string file_hash;
};

/// A model folder with its history: what `execute --model DIR` resumes from.
class ModelStore {
 public:
  /// Loads `dir` (save_model's files) and replays every history.jsonl entry
  /// newer than the folder's files. Throws InputError like load_model, or for
  /// a corrupt history line. A torn last line (no newline, or not JSON:
  /// never confirmed) is cut off the file with a warning, its bytes kept in
  /// history.jsonl.torn, when this process holds the folder's FolderLock or
  /// can take it; when another process holds it, it is only skipped.
  static ModelStore open(const std::filesystem::path& dir, const Pipeline& pipeline);

  const std::filesystem::path& dir() const { return dir_; }
  LearnedModel& model() { return model_; }
  const LearnedModel& model() const { return model_; }
  const std::vector<RefinementRecord>& history() const { return history_; }

  /// Applies `record` (its changes are already in model(); this assigns the
  /// next revision), appends it to history.jsonl, flushes, then rewrites the
  /// model files atomically. When bt.xml came from outside (tree_import_hash),
  /// an "imported" record goes first: the history says where the tree that
  /// the rewritten bt.xml carries on came from.
  void commit(RefinementRecord record);
  /// The "imported" record the next commit writes first, or nullptr.
  const RefinementRecord* pending_import() const {
    return pending_import_ ? &*pending_import_ : nullptr;
  }

  /// Reverts the latest change not yet undone, as a new "undo" record (an
  /// "imported" tree is a person's edit, never undone). Returns false if
  /// there is nothing to undo.
  bool undo_last();

  /// Reverts the change of `revision`, as a new "undo" record: its ranges go
  /// back where no later change moved them on; a grow only if no later change
  /// stands. Returns false if it cannot (unknown, already undone, an undo, or
  /// a grow with later changes).
  bool undo(long revision);

 private:
  void write_files();
  void append(RefinementRecord record);
  std::filesystem::path dir_;
  LearnedModel model_;
  std::vector<RefinementRecord> history_;
  std::optional<RefinementRecord> pending_import_;
};

/// Applies a record's effect to a model (range values, added actions, tree).
void apply_record(LearnedModel& model, const RefinementRecord& record);

/// Sets every RangeCondition of the tree to the model's current range for its
/// role: the post range of its action, the goal, or for a guard the
/// guard_range of the action's pre-condition (what the planner puts there).
void sync_tree_ranges(BehaviorTree& tree, const TaskModel& model);

/// Alg. 3: widens `r` to include `value` with margin epsilon * |value| beyond
/// it (the paper's (1 -/+ epsilon) * value for positive values, mirrored for
/// negative ones), the margin cut at the feature's `domain` (feature_domain:
/// a containment of 1 widens to 1, not 1.1). A value outside `domain` (a
/// distance beyond the world's workspace) or NaN changes nothing. Returns
/// true if `r` changed.
bool adapt_range(Range& r, double value, double epsilon, const Range& domain = {});

struct RefineOptions {
  double epsilon = 0.1;  // Alg. 3
  int max_changes = 40;  // give up (and report) after this many in one run
  /// Wait this many ticks with the root failing before calling it stuck (an
  /// object may still be falling); 0 = one second of ticks.
  long settle_ticks = 0;
  /// A livelock: the tree stays RUNNING while the tick goes back to the same
  /// action (one it started before another that was running) at least
  /// `livelock_returns` times within `livelock_s` seconds of simulated time,
  /// no action that had not run yet starting in between. The engine then
  /// asks about the check that sent the tick back, as for a failure.
  /// livelock_returns = 0 turns the rule off.
  double livelock_s = 20;
  int livelock_returns = 3;
};

/// Table 4 of the paper: changes per action and feature, for pre- and
/// post-conditions, with totals. Every change of the model is counted, each
/// kind in its own column and all of them in the totals:
/// - asked for (`pre`, `post`): the ranges the dialogue changed;
/// - followed (`followed`): pre-conditions widened without a question along a
///   confirmed action's motion (`follow_confirmed`);
/// - propagated (`propagated`, `propagated_post`): ranges Alg. 1's adjacency
///   step widened as a consequence of a change (history.jsonl holds them in
///   the same record);
/// - retries (`retries`, per action): "no, it did not succeed", the action
///   run again (`resolution: retry`), which changes no range.
/// `pre_total` counts every pre-row change (asked, followed, propagated; the
/// goal is a pre row), `post_total` every post change; `total()` adds the
/// retries.
struct ChangeTable {
  using Cells = std::map<std::string, std::map<std::string, int>>;  // action -> feature -> count
  Cells pre, post;                     // asked for: changes the dialogue made
  Cells followed;                      // pre-conditions widened along a confirmed action's motion
  Cells propagated, propagated_post;   // widened by the adjacency step (pre rows, post rows)
  std::map<std::string, int> retries;  // action -> times run again on "no, it did not succeed"
  int pre_total = 0, post_total = 0;
  int followed_total = 0;    // of pre_total, the followed ones
  int propagated_total = 0;  // of pre_total and post_total, the propagated ones
  int retries_total = 0;
  enum class Kind { Asked, Followed, Propagated };
  void add(const RangeChange& c, Kind kind = Kind::Asked);
  void add_retry(const std::string& action);
  /// The asked-for changes alone (pre_total + post_total without the
  /// followed and propagated ones).
  int asked_total() const { return pre_total + post_total - followed_total - propagated_total; }
  int total() const { return pre_total + post_total + retries_total; }
};

struct RefinementReport {
  ExecutionReport execution;
  std::vector<RefinementRecord> records;  // this run's, in order
  ChangeTable table;
  int questions = 0;
  /// Widenings of a guard the user had confirmed for the running action,
  /// made without a new question while the action's own motion carried the
  /// feature further out (records; their range changes are in table.followed
  /// and in table's totals).
  int followed = 0;
  bool gave_up = false;  // max_changes reached
  /// A user who can be wrong (docs/refinement.md): answers taken back (the
  /// user's own undo, or the earlier answer of a contradiction that lost),
  /// contradictions with earlier answers asked about, requests for an
  /// action's info, and the time the robot waited for late answers.
  int undone = 0;
  int contradictions = 0;
  int info_requests = 0;
  double waited_s = 0;
  /// The questions and answers of dialogues the user started over by taking
  /// an answer back before anything was committed (so in no record).
  std::vector<std::pair<std::string, std::string>> taken_back;
  /// The dialogue of the last failure that no answer could resolve (it
  /// changed nothing, so it is not in the history), if the run ended so.
  std::vector<std::pair<std::string, std::string>> unresolved;
};

class Refiner {
 public:
  /// All references must outlive the refiner.
  Refiner(Session& session, ModelStore& store, Teacher& teacher, RefineOptions options = {});
  ~Refiner();
  RefinementReport execute(const ExecuteOptions& options);

 private:
  struct Run;
  Session& session_;
  ModelStore& store_;
  Teacher& teacher_;
  RefineOptions options_;
};

/// One execution of a model folder (`ilbert execute` and `run`): refined by
/// a teacher if there is one (`teacher`, else stages.teacher) and
/// `no_teacher` is not set, else without help.
struct ModelExecution {
  bool refined = false;         // with a teacher: `refinement` holds the report
  RefinementReport refinement;  // refinement.execution is the run either way
  int revision = 0;             // the model's revision after the run
  bool success() const { return refinement.execution.success; }
};
ModelExecution execute_model_folder(Session& session, const std::filesystem::path& model_dir,
                                    const std::string& teacher, bool no_teacher,
                                    const ExecuteOptions& options);

/// The paper's refinement study (§4.3, Table 4) on simulated users: for
/// each seed, the pipeline's demonstrations (cohort seed = seed), learning, a
/// first execution in the scenario from start seed `seed` refined by the
/// teacher, then a second execution of the refined model from a new start
/// state drawn the same way (`seed + second_offset`).
struct StudyOptions {
  std::string scenario;
  int seeds = 20;
  std::uint64_t first_seed = 1;
  std::uint64_t second_offset = 100;
  std::string teacher;             // empty = stages.teacher
  YAML::Node teacher_params;       // merged over the teacher's stage params (the users)
  std::filesystem::path work_dir;  // one folder per seed: recordings, model
};

struct StudyRun {
  std::uint64_t seed = 0;
  bool success = false;
  int pre = 0, post = 0;  // every range change, followed and propagated ones included
  int followed = 0;       // of pre + post, the changes made along a confirmed motion
  int propagated = 0;     // of pre + post, the adjacency step's
  int retries = 0;        // actions run again (no range changed; in total())
  int total() const { return pre + post + retries; }
  int questions = 0;
  /// The user's slips (RefinementReport): info asked for, contradictions
  /// asked about, answers taken back.
  int info_requests = 0, contradictions = 0, undone = 0;
  std::string failure;
};

struct StudyResult {
  std::string scenario;
  std::vector<StudyRun> first, second;
  ChangeTable first_table, second_table;  // summed over seeds
  int successes(const std::vector<StudyRun>& runs) const;
  double mean_pre(const std::vector<StudyRun>& runs) const;
  double mean_post(const std::vector<StudyRun>& runs) const;
  double mean_followed(const std::vector<StudyRun>& runs) const;
  double mean_propagated(const std::vector<StudyRun>& runs) const;
  double mean_retries(const std::vector<StudyRun>& runs) const;
};

StudyResult run_refinement_study(Session& session, const StudyOptions& options);

}  // namespace ilbert
