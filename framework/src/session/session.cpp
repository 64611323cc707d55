// The pipeline's stages in data-flow order (BRIEF.md "Data flow").
#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>

#include "ilbert/features.hpp"
#include "ilbert/session.hpp"

namespace ilbert {

namespace fs = std::filesystem;

Session::Session(Pipeline pipeline, const PluginRegistry& registry, Progress& progress)
    : pipeline_(std::move(pipeline)), registry_(registry), progress_(progress) {
  if (!pipeline_.world.empty()) world_ = World::load(pipeline_.world);
}

Session::~Session() = default;

template <class T>
PluginPtr<T> Session::make(const std::string& role, const YAML::Node* overrides) {
  const StageSpec* stage = pipeline_.stage(role);
  if (!stage)
    throw InputError(SourceLocation{pipeline_.file.string()},
                     "the pipeline declares no stages." + role + " (needed here)");
  PluginContext ctx;
  ctx.pipeline = &pipeline_;
  ctx.role = role;
  ctx.base_dir = pipeline_.dir;
  ctx.where = stage->params_where;
  YAML::Node params = overrides ? merge_yaml(stage->params, *overrides) : stage->params;
  ctx.where.file = pipeline_.file.string();
  return registry_.create<T>(stage->plugin, params, ctx);
}

DemoSource& Session::demo_source() {
  if (!demos_) demos_ = make<DemoSource>("demos");
  return *demos_;
}
Extractor& Session::extractor() {
  if (!extractor_) extractor_ = make<Extractor>("extractor");
  return *extractor_;
}
Segmenter& Session::segmenter() {
  if (!segmenter_) segmenter_ = make<Segmenter>("segmenter");
  return *segmenter_;
}
ConditionLearner& Session::learner() {
  if (!learner_) learner_ = make<ConditionLearner>("learner");
  return *learner_;
}
Planner& Session::planner() {
  if (!planner_) planner_ = make<Planner>("planner");
  return *planner_;
}

PluginPtr<Backend> Session::make_backend(const std::string& scenario) {
  PluginPtr<Backend> backend;
  if (scenario.empty()) {
    backend = make<Backend>("backend");
  } else {
    const ScenarioSpec* sc = pipeline_.scenario(scenario);
    if (!sc) {
      std::string known;
      for (const auto& s : pipeline_.scenarios) known += (known.empty() ? "" : ", ") + s.name;
      throw InputError(SourceLocation{pipeline_.file.string()},
                       "unknown scenario '" + scenario +
                           "' (declared: " + (known.empty() ? "none" : known) + ")");
    }
    backend = make<Backend>("backend", sc->backend ? &sc->backend : nullptr);
  }
  backend->bind_actions(pipeline_.actions);
  return backend;
}

std::vector<fs::path> Session::make_demos(const DemoRequest& request) {
  auto dirs = demo_source().produce(request, progress_);
  spdlog::info("{} recordings from stages.demos", dirs.size());
  return dirs;
}

Demonstration Session::prepare(const Recording& recording) {
  std::vector<std::string> entities;
  for (const auto& e : pipeline_.entities) entities.push_back(e.name);
  NoProgress quiet;
  PoseTrack track = extractor().extract(recording, entities, quiet);
  if (track.entities != entities || track.data.cols() != 7 * static_cast<long>(entities.size()))
    throw LogicError(
        "extractor '" + pipeline_.stage("extractor")->plugin +
        "' broke its contract: the pose track must hold the pipeline's entities in order");
  FeatureComputer conditions(condition_feature_specs(pipeline_), entities, world());
  FeatureComputer classifier(classifier_feature_specs(pipeline_), entities, world());
  Demonstration d;
  d.id = recording.id();
  d.features = conditions.compute(track);
  d.segments = segmenter().segment(classifier.compute(track), recording);
  if (d.segments.empty())
    throw InputError(SourceLocation{recording.dir.string()},
                     "the segmenter found no action in this recording");
  return d;
}

std::vector<Demonstration> Session::prepare_all(const std::vector<fs::path>& recordings) {
  std::vector<Demonstration> demos;
  long i = 0;
  for (const auto& dir : recordings) {
    demos.push_back(prepare(Recording::load(dir)));
    progress_.update("recordings prepared", ++i, static_cast<long>(recordings.size()));
  }
  return demos;
}

LearnedModel Session::learn(const std::vector<Demonstration>& demos) {
  LearnedModel m;
  m.task = pipeline_.task;
  m.model = learner().learn(demos);
  m.tree = planner().build(m.model);
  return m;
}

namespace {

/// Maps the tree's action indices (TaskModel order) to the backend's (pipeline order).
class BackendRunner final : public ActionRunner {
 public:
  BackendRunner(Backend& backend, std::vector<int> to_backend, const TaskModel& model,
                ExecutionReport& report)
      : backend_(backend), to_backend_(std::move(to_backend)), model_(model), report_(report) {}
  Status start(int action) override {
    report_.actions_started.push_back(model_.actions.at(action).name);
    spdlog::info("start {}", model_.actions.at(action).name);
    return backend_.start(to_backend_.at(action));
  }
  Status update(int action) override { return backend_.update(to_backend_.at(action)); }
  void halt(int action) override {
    report_.halted.push_back(model_.actions.at(action).name);
    spdlog::info("halt {}", model_.actions.at(action).name);
    backend_.halt(to_backend_.at(action));
  }

 private:
  Backend& backend_;
  std::vector<int> to_backend_;
  const TaskModel& model_;
  ExecutionReport& report_;
};

std::string describe_failure(const TreeExecutor& ex, const TickReport& r,
                             const std::vector<double>& f, const TaskModel& model) {
  if (r.failed_condition < 0) return "the tree failed without a failing condition";
  const BtNode& n = ex.tree().node(r.failed_condition);
  std::ostringstream s;
  const auto& ctx = r.failed_context;
  const char* role = ctx.role == ConditionRole::Goal   ? "goal"
                     : ctx.role == ConditionRole::Pre  ? "pre-condition"
                     : ctx.role == ConditionRole::Post ? "post-condition"
                                                       : "condition";
  s << role;
  if (ctx.action >= 0 && ctx.action < static_cast<int>(model.actions.size()))
    s << " of " << model.actions[ctx.action].name;
  s << " " << n.feature << " in [" << n.condition.range.lo << ", " << n.condition.range.hi
    << "] failed: value " << f.at(n.condition.feature);
  return s.str();
}

/// The success check's conditions index its own feature list, in order.
bool holds_all(const ConditionSet& success, const std::vector<double>& values) {
  for (size_t i = 0; i < success.size(); ++i)
    if (!success[i].range.contains(values[i])) return false;
  return true;
}

}  // namespace

ExecutionReport Session::execute(const LearnedModel& model, const ExecuteOptions& options) {
  ExecutionReport report;
  auto backend = make_backend(options.scenario);
  backend->reset(options.seed);

  std::vector<int> to_backend;
  for (const auto& a : model.model.actions) {
    int idx = pipeline_.action_index(a.name);
    if (idx < 0)
      throw InputError(SourceLocation{pipeline_.file.string()},
                       "the model's action '" + a.name + "' is not an action of this pipeline");
    to_backend.push_back(idx);
  }
  std::vector<std::string> entities;
  for (const auto& e : pipeline_.entities) entities.push_back(e.name);
  std::vector<FeatureSpec> specs;
  for (const auto& name : model.model.features) {
    int i = pipeline_.feature_index(name);
    if (i < 0)
      throw InputError(SourceLocation{pipeline_.file.string()},
                       "the model's feature '" + name + "' is not in this pipeline");
    specs.push_back(pipeline_.features[i]);
  }
  FeatureComputer features(specs, entities, world());
  std::vector<FeatureSpec> check_specs;
  for (const auto& name : pipeline_.execution.success_features)
    check_specs.push_back(pipeline_.features[pipeline_.feature_index(name)]);
  FeatureComputer checks(check_specs, entities, world());

  TreeExecutor executor(model.tree, features.size());
  BackendRunner runner(*backend, to_backend, model.model, report);
  const double dt = 1.0 / pipeline_.execution.tick_hz;
  const long max_ticks = options.max_ticks > 0 ? options.max_ticks : pipeline_.execution.max_ticks;
  // A failed root with no action running means the world only changes by
  // itself (an object still falling): wait this long before calling it stuck.
  const long settle_ticks = std::max<long>(1, std::lround(pipeline_.execution.tick_hz));

  std::vector<double> values(features.size());
  std::vector<Pose> previous;
  auto observe = [&](FeatureComputer& fc, std::vector<double>& out, bool advance) {
    PoseFrame frame = backend->observe(entities);
    fc.compute_frame(frame.poses, previous.empty() ? nullptr : &previous, dt, out.data());
    if (advance) previous = frame.poses;
  };

  long failing = 0;
  Status status = Status::Running;
  TickReport last;
  for (long t = 0; t < max_ticks; ++t) {
    observe(features, values, true);
    status = executor.tick(values.data(), runner);
    last = executor.last_tick();
    if (options.on_tick) options.on_tick(last, values);
    ++report.ticks;
    if (status == Status::Success) break;
    failing = status == Status::Failure ? failing + 1 : 0;
    if (failing >= settle_ticks) break;
    backend->step(dt);
  }
  executor.halt(runner);
  for (long t = 0; t < settle_ticks; ++t) backend->step(dt);  // let released objects come to rest

  report.status = status;
  report.seconds = backend->time();
  report.feature_names = model.model.features;
  observe(features, values, false);
  report.final_features = values;
  std::vector<double> check_values(checks.size());
  observe(checks, check_values, false);
  // Without a declared check, the tree's own verdict is all there is.
  report.success = pipeline_.execution.success.empty()
                       ? status == Status::Success
                       : holds_all(pipeline_.execution.success, check_values);
  if (status == Status::Failure)
    report.failure = describe_failure(executor, last, values, model.model);
  else if (status == Status::Running)
    report.failure =
        "out of ticks (" + std::to_string(max_ticks) + ") with an action still running";
  else if (!report.success)
    report.failure = "the tree reached its goal but the success check failed";
  return report;
}

void validate_with_plugins(const Pipeline& pipeline, const PluginRegistry& registry) {
  std::vector<InputError> errors;
  auto collect = [&](auto&& fn) {
    try {
      fn();
    } catch (const InputErrors& e) {
      errors.insert(errors.end(), e.errors().begin(), e.errors().end());
    } catch (const InputError& e) {
      errors.push_back(e);
    }
  };
  NoProgress quiet;
  std::unique_ptr<Session> session;
  collect([&] { session = std::make_unique<Session>(pipeline, registry, quiet); });
  if (!session) throw InputErrors(std::move(errors));
  if (pipeline.stage("demos")) collect([&] { session->demo_source(); });
  if (pipeline.stage("extractor")) collect([&] { session->extractor(); });
  if (pipeline.stage("segmenter")) collect([&] { session->segmenter(); });
  if (pipeline.stage("learner")) collect([&] { session->learner(); });
  if (pipeline.stage("planner")) collect([&] { session->planner(); });
  if (pipeline.stage("backend")) {
    collect([&] { session->make_backend(""); });
    for (const auto& s : pipeline.scenarios) collect([&] { session->make_backend(s.name); });
  }
  if (!errors.empty()) throw InputErrors(std::move(errors));
}

}  // namespace ilbert
