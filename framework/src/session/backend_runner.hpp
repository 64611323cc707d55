// Running a learned tree on a backend: shared by Session::execute and the
// refinement engine (internal to the kernel).
#pragma once

#include <algorithm>
#include <functional>
#include <string>
#include <vector>

#include "ilbert/features.hpp"
#include "ilbert/motions.hpp"
#include "ilbert/session.hpp"

namespace ilbert {

/// Maps the tree's action indices (TaskModel order) to the backend's
/// (pipeline order), records what ran, and stops an action that outruns its
/// `timeout` (halts it, throws ExecutionFault).
class BackendRunner final : public ActionRunner {
 public:
  BackendRunner(Backend& backend, std::vector<int> to_backend, const TaskModel& model,
                const Pipeline& pipeline, ExecutionReport& report);
  Status start(int action) override;
  Status update(int action) override;
  void halt(int action) override;
  /// After a model change (actions added): the new mapping.
  void remap(std::vector<int> to_backend) { to_backend_ = std::move(to_backend); }
  /// A run without a teacher: an action whose pipeline action has no
  /// `timeout` may run default_timeout() seconds (or three times the longest
  /// learned motion it was started along: a robot following a person's
  /// motion at its own speed limits takes longer than the person) in total
  /// over its restarts until another action starts (a streak); past that it
  /// is halted and the
  /// run stops (ExecutionFault, Kind::Timeout) instead of restarting until
  /// max_ticks.
  void use_default_timeouts() { default_timeouts_ = true; }
  /// The learned motions the actions follow (start_action); both must
  /// outlive the runner. Without: every action runs its primitive.
  void use_motions(const std::vector<LearnedMotion>* motions, const MotionLearners* learners) {
    motions_ = motions;
    motion_learners_ = learners;
  }
  /// Called at each action's start with the motion it follows (no points:
  /// its primitive's own); ExecuteOptions::on_motion.
  void on_motion(std::function<void(const Trajectory&)> f) { on_motion_ = std::move(f); }

 private:
  Backend& backend_;
  std::vector<int> to_backend_;
  const TaskModel& model_;
  const Pipeline& pipeline_;
  ExecutionReport& report_;
  std::vector<double> started_;  // backend time of the last start, per model action
  bool default_timeouts_ = false;
  const std::vector<LearnedMotion>* motions_ = nullptr;
  const MotionLearners* motion_learners_ = nullptr;
  std::function<void(const Trajectory&)> on_motion_;
  // The streak: the action started last and its starts since another action
  // started; the seconds its ended runs took; whether one runs now.
  int streak_action_ = -1;
  int streak_starts_ = 0;
  double streak_spent_ = 0.0;
  double streak_planned_ = 0.0;  // the longest learned motion it started along, s
  bool streak_running_ = false;
  /// Books the time of the streak's run that ended (or was halted) now.
  void ended(int action);
};

/// The features a model's tree reads, and the pipeline's success check, both
/// computed from the backend's poses.
struct ExecutionWorld {
  ExecutionWorld(const Pipeline& pipeline, const World* world, const TaskModel& model,
                 Backend& backend);

  const Pipeline& pipeline;
  Backend& backend;
  std::vector<int> to_backend;  // model action -> pipeline action
  std::vector<std::string> entities;
  FeatureComputer features;  // the model's features, model order
  FeatureComputer checks;    // execution.success features
  FeatureComputer guards;    // execution.safety features, parallel to pipeline.execution.safety
  double dt;
  /// The backend's clock when the run began (after its reset): a robot's
  /// clock need not start at 0, and a report gives the run's length.
  double start_time = 0.0;

  /// After the backend's reset: the run starts now.
  void started() { start_time = backend.time(); }
  /// Robot seconds since started().
  double elapsed() const { return backend.time() - start_time; }
  /// The model's feature values now (and the safety guards' from the same
  /// poses). `advance`: remember these poses for the next velocity.
  void observe(std::vector<double>& out, bool advance);
  /// Throws ExecutionFault (Kind::Safety, the guard's name) if a guard fails
  /// on the last observation: call it before every tick.
  void check_safety() const;
  long settle_ticks() const;
  /// Lets objects come to rest, then fills status, time, final features and
  /// the success check.
  void finish(ExecutionReport& report, Status status, std::vector<double>& values);

 private:
  std::vector<Pose> previous_;
  std::vector<double> guard_values_;
};

/// After an ExecutionFault: halts the tree (so the robot), never throwing
/// again, and fills the report: status Failure, not a success, the fault.
/// `world` is asked for the final state unless the backend itself failed.
void stop_on_fault(TreeExecutor& executor, ActionRunner& runner, ExecutionWorld& world,
                   const ExecutionFault& fault, std::vector<double>& values,
                   ExecutionReport& report);

std::vector<int> backend_indices(const TaskModel& model, const Pipeline& pipeline);

/// Ticks `model`'s tree on `backend` until it succeeds, stays failed for a
/// second or `max_ticks` pass, without a teacher: Session::execute, and the
/// dry runs of learning. `start` sets up the episode (inside the fault
/// handling); `hooks` (may be null) gives on_tick and on_step.
ExecutionReport tick_tree(const Pipeline& pipeline, const World* world, const LearnedModel& model,
                          Backend& backend, const std::function<void()>& start, long max_ticks,
                          const ExecuteOptions* hooks);

/// "pre-condition of move_to_trash dis_hand_trash in [lo, hi] failed: value v".
std::string describe_failure(const TreeExecutor& ex, const TickReport& r,
                             const std::vector<double>& f, const TaskModel& model);

/// The failures of decorators a user added (TickReport::failed_decorators)
/// since the last clear(): a tight Timeout or an exhausted Retry is the
/// cause a failure's message names first, not only the state it left.
class DecoratorFailures {
 public:
  /// `tree`: the one `r` was ticked on (described now: a refinement may
  /// renumber its nodes later).
  void add(const TickReport& r, const BehaviorTree& tree) {
    for (NodeId d : r.failed_decorators) {
      const std::string what = describe_decorator_failure(tree, d);
      auto it =
          std::find_if(seen_.begin(), seen_.end(), [&](const auto& s) { return s.first == what; });
      if (it == seen_.end())
        seen_.emplace_back(what, 1);
      else
        ++it->second;
    }
  }
  bool empty() const { return seen_.empty(); }
  void clear() { seen_.clear(); }
  /// "the Timeout (450 ms) around move_to_trashcan ran out (3 times)", joined by "; ".
  std::string describe() const {
    std::string out;
    for (const auto& [what, n] : seen_)
      out += (out.empty() ? "" : "; ") + what + (n > 1 ? " (" + std::to_string(n) + " times)" : "");
    return out;
  }

 private:
  std::vector<std::pair<std::string, int>> seen_;  // in the order they first failed
};

}  // namespace ilbert
