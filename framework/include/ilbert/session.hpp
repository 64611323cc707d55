// The pipeline as a whole: the stages of one pipeline file instantiated from
// the registry and run in the brief's data-flow order. The CLI's demos, learn,
// execute and run commands are thin wrappers around a Session.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ilbert/action_model.hpp"
#include "ilbert/backend.hpp"
#include "ilbert/behavior_tree.hpp"
#include "ilbert/condition_learner.hpp"
#include "ilbert/demo_source.hpp"
#include "ilbert/extractor.hpp"
#include "ilbert/motions.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert/planner.hpp"
#include "ilbert/plugin_registry.hpp"
#include "ilbert/progress.hpp"
#include "ilbert/recording.hpp"
#include "ilbert/rehearsal.hpp"
#include "ilbert/segmenter.hpp"
#include "ilbert/teacher.hpp"
#include "ilbert/world.hpp"

namespace ilbert {

/// A learned model: the conditions and the tree built from them.
struct LearnedModel {
  std::string task;
  TaskModel model;
  BehaviorTree tree;
  /// Confirmed refinements applied (history.jsonl entries); 0 = as learned.
  long revision = 0;
  /// The pipeline's execution.safety (learn and load_model copy them): bt.xml
  /// carries them at its root. The runtime checks the pipeline's own.
  std::vector<SafetyGuard> safety;
  /// What learn's rehearsal widened (not saved: the ranges are).
  RehearsalReport rehearsal;
  /// The learned motions of the actions with a `motion:` (motions.yaml).
  std::vector<LearnedMotion> motions;
  /// Their motion learners, which plan them at run time (not saved:
  /// Session::learn and Session::attach_motions fill them).
  MotionLearners motion_learners;
};

/// Model folder format version (conditions.yaml `ilbert_model:`).
inline constexpr int kModelVersion = 1;

/// Writes conditions.yaml, motions.yaml (when the model has learned
/// motions), bt.xml, bt.dot and bt.svg into `dir`, each atomically
/// (history.jsonl is the refinement engine's, append-only).
void save_model(const LearnedModel& model, const std::filesystem::path& dir);
/// Writes only conditions.yaml (atomically): what learn found when no tree
/// could be planned from it (UnplannedError), for inspection.
void save_conditions(const LearnedModel& model, const std::filesystem::path& dir);

/// learn() learned the conditions but could not plan a tree from them.
class UnplannedError : public PlanningError {
 public:
  UnplannedError(const std::string& what, LearnedModel model);
  ~UnplannedError() override;
  const LearnedModel& model() const { return *model_; }

 private:
  std::shared_ptr<const LearnedModel> model_;  // exceptions are copied
};

/// Reads a model folder written by save_model (without replaying
/// history.jsonl: ModelStore does that). Throws InputError naming the file and
/// line if it is missing, corrupt, or learned on other features.
LearnedModel load_model(const std::filesystem::path& dir, const Pipeline& pipeline);
/// The revision recorded in bt.xml (its `ilbert revision` comment), or -1.
long tree_revision(const std::filesystem::path& dir);
/// "" if `dir`/bt.xml is the tree save_model wrote (its comment carries the
/// tree's hash) or older than that comment; else the FNV-1a hash of the file
/// (16 hex digits): it came from outside (Groot2, a BT.CPP application, an
/// editor), and ModelStore records that in history.jsonl.
std::string tree_import_hash(const std::filesystem::path& dir);

struct ExecuteOptions {
  std::string scenario;    // empty = none
  std::uint64_t seed = 1;  // start state
  long max_ticks = 0;      // 0 = the pipeline's execution.max_ticks
  /// Every tick's report and feature vector (may be empty).
  std::function<void(const TickReport&, const std::vector<double>&)> on_tick;
  /// Every tick, just before on_tick, the backend as observed (a live view
  /// reads its poses and facts; may be empty).
  std::function<void(const Backend&)> on_step;
  /// Each action's start: the learned motion it follows, in the frame of
  /// its target entity (Trajectory), or no points where it runs its
  /// primitive (a live view draws the path ahead; may be empty).
  std::function<void(const Trajectory&)> on_motion;
};

struct ExecutionReport {
  Status status = Status::Idle;  // the tree's: Success, Failure (stuck) or Running (out of ticks)
  /// The ground-truth check (the pipeline's execution.success) after settling;
  /// true when the pipeline declares none.
  bool check = false;
  /// The run succeeded: the tree returned SUCCESS *and* the check holds. A
  /// goal that holds in the world while the tree failed is not a success.
  bool success = false;
  long ticks = 0;
  double seconds = 0;                        // simulated time
  std::vector<std::string> actions_started;  // in order
  std::vector<std::string> halted;           // actions halted mid-way, in order
  std::string failure;                       // why it stopped, if it did not succeed
  /// The run was stopped by an ExecutionFault: "backend", "timeout" or
  /// "safety" (fault_kind_name); empty otherwise. The robot was halted.
  std::string fault;
  std::string safety_guard;  // the guard that fired (fault "safety")
  /// What the scenario did to the world during the run (Backend::disturbances).
  std::vector<std::string> disturbances;
  std::vector<std::string> feature_names;
  std::vector<double> final_features;
};

class Session {
 public:
  /// `registry` and `progress` must outlive the session.
  Session(Pipeline pipeline, const PluginRegistry& registry, Progress& progress);
  ~Session();

  const Pipeline& pipeline() const { return pipeline_; }
  const World* world() const { return world_ ? &*world_ : nullptr; }

  /// stages.demos: writes recordings, returns their folders.
  std::vector<std::filesystem::path> make_demos(const DemoRequest& request);
  /// Fewest frames a demonstration may have (a third of a second at 30 fps).
  static constexpr int kMinDemoFrames = 10;
  /// extractor -> condition and classifier features -> segmenter. Throws
  /// InputError naming the recording if it is of another task, shorter than
  /// kMinDemoFrames or has an entity without any valid pose.
  Demonstration prepare(const Recording& recording);
  std::vector<Demonstration> prepare_all(const std::vector<std::filesystem::path>& recordings);
  /// stages.learner, then stages.planner.
  LearnedModel learn(const std::vector<Demonstration>& demos);
  /// Runs the model's tree on stages.backend (with the scenario's overrides).
  ExecutionReport execute(const LearnedModel& model, const ExecuteOptions& options);

  /// The stage plugins, created on first use. Throw InputError if the
  /// pipeline lacks the stage.
  DemoSource& demo_source();
  Extractor& extractor();
  Segmenter& segmenter();
  ConditionLearner& learner();
  Planner& planner();
  /// The motion learners the pipeline's actions name (`motion:`), created on
  /// first use: stages.motion's params for its plugin, the schema defaults
  /// for another.
  const MotionLearners& motion_learners();
  /// Fills model.motion_learners with the learners its motions name (a
  /// loaded model has none). Throws InputError for an unknown plugin.
  void attach_motions(LearnedModel& model);
  /// A fresh backend configured for `scenario` (empty = none), actions bound.
  PluginPtr<Backend> make_backend(const std::string& scenario);
  /// The teacher `name` (empty = stages.teacher's plugin) with stages.teacher
  /// params if it is that plugin, merged with the scenario's teacher overrides.
  /// With `seed`, that is the teacher's `seed` param if its schema has one:
  /// one simulated user per seed (the refinement study). `overrides` (a map)
  /// is merged over stages.teacher's params and under the scenario's: the
  /// study's simulated users (`study.teacher_params`).
  PluginPtr<Teacher> make_teacher(const std::string& name, const std::string& scenario,
                                  std::optional<std::uint64_t> seed = std::nullopt,
                                  const YAML::Node& overrides = YAML::Node());

 private:
  template <class T>
  PluginPtr<T> make(const std::string& role, const YAML::Node* overrides = nullptr);
  /// stages.planner on the learned model; with `backend` (one that can set up
  /// a state), the order of G whose tree does best in the dry runs
  /// (dry_run.hpp). Throws UnplannedError if no order can be planned.
  void plan(LearnedModel& m, const std::vector<Demonstration>& demos, Backend* backend);

  Pipeline pipeline_;
  const PluginRegistry& registry_;
  Progress& progress_;
  std::optional<World> world_;
  PluginPtr<DemoSource> demos_;
  PluginPtr<Extractor> extractor_;
  PluginPtr<Segmenter> segmenter_;
  PluginPtr<ConditionLearner> learner_;
  PluginPtr<Planner> planner_;
  MotionLearners motion_learners_;
  bool motion_learners_made_ = false;
};

/// Instantiates every declared stage (so each plugin's configure checks its
/// params) and binds the actions to the backend, collecting every InputError.
/// Throws InputErrors if there were any.
void validate_with_plugins(const Pipeline& pipeline, const PluginRegistry& registry);

/// session.learn(demos); when no tree can be planned from the learned
/// conditions (UnplannedError), `keep` is given them to write into `dir`
/// (save_conditions, for inspection) and a PlanningError says they are in
/// `dir`/conditions.yaml.
LearnedModel learn_or_keep_conditions(Session& session, const std::vector<Demonstration>& demos,
                                      const std::filesystem::path& dir,
                                      const std::function<void(const LearnedModel&)>& keep);

}  // namespace ilbert
