// The pipeline's stages in data-flow order (BRIEF.md "Data flow").
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>
#include <optional>

#include <cmath>
#include <sstream>

#include "ilbert/bt_export.hpp"
#include "ilbert/dry_run.hpp"
#include "ilbert/features.hpp"
#include "ilbert/rehearsal.hpp"
#include "ilbert/session.hpp"
#include "session/backend_runner.hpp"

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
  YAML::Node params = overrides ? merge_yaml(stage->params, *overrides) : stage->params;
  return registry_.create<T>(stage->plugin, params, stage_context(pipeline_, role, stage));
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

const MotionLearners& Session::motion_learners() {
  if (motion_learners_made_) return motion_learners_;
  const StageSpec* stage = pipeline_.stage("motion");
  for (const auto& a : pipeline_.actions) {
    if (a.motion.empty() || motion_learners_.count(a.motion)) continue;
    PluginPtr<MotionLearner> p;
    if (stage && stage->plugin == a.motion) {
      p = make<MotionLearner>("motion");
    } else {
      PluginContext ctx;
      ctx.pipeline = &pipeline_;
      ctx.role = "motion";
      ctx.base_dir = pipeline_.dir;
      ctx.where = a.motion_where;
      p = registry_.create<MotionLearner>(a.motion, YAML::Node(YAML::NodeType::Map), ctx);
    }
    // shared_ptr keeps the PluginDeleter, and with it the plugin's library.
    motion_learners_[a.motion] = std::shared_ptr<const MotionLearner>(std::move(p));
  }
  motion_learners_made_ = true;
  return motion_learners_;
}

void Session::attach_motions(LearnedModel& model) {
  const MotionLearners& known = motion_learners();
  for (const auto& m : model.motions) {
    if (model.motion_learners.count(m.plugin)) continue;
    auto it = known.find(m.plugin);
    if (it != known.end()) {
      model.motion_learners[m.plugin] = it->second;
      continue;
    }
    // A motion of a plugin no action of this pipeline names any more: it is
    // never started, but planning it must not fail on a missing learner.
    PluginContext ctx;
    ctx.pipeline = &pipeline_;
    ctx.role = "motion";
    ctx.base_dir = pipeline_.dir;
    ctx.where = SourceLocation{pipeline_.file.string()};
    auto p = registry_.create<MotionLearner>(m.plugin, YAML::Node(YAML::NodeType::Map), ctx);
    model.motion_learners[m.plugin] = std::shared_ptr<const MotionLearner>(std::move(p));
  }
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

PluginPtr<Teacher> Session::make_teacher(const std::string& name, const std::string& scenario,
                                         std::optional<std::uint64_t> seed,
                                         const YAML::Node& overrides) {
  const StageSpec* stage = pipeline_.stage("teacher");
  const std::string plugin = name.empty() ? (stage ? stage->plugin : std::string()) : name;
  if (plugin.empty())
    throw InputError(SourceLocation{pipeline_.file.string()},
                     "no teacher: declare stages.teacher or pass --teacher NAME");
  YAML::Node params =
      stage && stage->plugin == plugin ? stage->params : YAML::Node(YAML::NodeType::Map);
  if (overrides && overrides.IsMap()) params = merge_yaml(params, overrides);
  if (!scenario.empty()) {
    const ScenarioSpec* sc = pipeline_.scenario(scenario);
    if (sc && sc->teacher && !sc->teacher.IsNull()) params = merge_yaml(params, sc->teacher);
  }
  if (seed) {
    const PluginInfo* info = registry_.find(plugin);
    if (info && nlohmann::json::parse(info->params_schema)["properties"].contains("seed")) {
      YAML::Node with_seed;
      with_seed["seed"] = *seed;
      params = merge_yaml(params, with_seed);
    }
  }
  return registry_.create<Teacher>(plugin, params, stage_context(pipeline_, "teacher", stage));
}

std::vector<fs::path> Session::make_demos(const DemoRequest& request) {
  auto dirs = demo_source().produce(request, progress_);
  spdlog::info("{} recordings from stages.demos", dirs.size());
  return dirs;
}

Demonstration Session::prepare(const Recording& recording) {
  const std::vector<std::string> entities = pipeline_.entity_names();
  const SourceLocation where{recording.dir.string()};
  if (recording.meta.task != pipeline_.task)
    throw InputError(where, "a recording of task '" + recording.meta.task + "', the pipeline is '" +
                                pipeline_.task + "'");
  NoProgress quiet;
  PoseTrack track = extractor().extract(recording, entities, quiet);
  if (track.entities != entities || track.data.cols() != 7 * static_cast<long>(entities.size()))
    throw LogicError(
        "extractor '" + pipeline_.stage("extractor")->plugin +
        "' broke its contract: the pose track must hold the pipeline's entities in order");
  // A demonstration too short to hold a movement, or with an entity never
  // seen, teaches conditions the robot cannot meet: refused, not learned.
  if (track.frames() < kMinDemoFrames)
    throw InputError(where, std::to_string(track.frames()) +
                                " frames: a demonstration needs at least " +
                                std::to_string(kMinDemoFrames));
  for (int e = 0; e < static_cast<int>(entities.size()); ++e) {
    int valid = 0;
    for (int f = 0; f < track.frames(); ++f) valid += track.pose(f, e).valid() ? 1 : 0;
    if (valid == 0)
      throw InputError(where, "entity '" + entities[e] + "' has no valid pose in any of its " +
                                  std::to_string(track.frames()) + " frames");
    if (valid < track.frames() / 2)
      spdlog::warn("{}: entity '{}' is missing in {} of {} frames", recording.dir.string(),
                   entities[e], track.frames() - valid, track.frames());
  }
  FeatureComputer conditions(condition_feature_specs(pipeline_), entities, world());
  FeatureComputer classifier(classifier_feature_specs(pipeline_), entities, world());
  Demonstration d;
  d.id = recording.id();
  d.features = conditions.compute(track);
  d.segments = segmenter().segment(classifier.compute(track), recording);
  d.start = rest_poses(track);
  d.track = std::move(track);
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
  m.safety = pipeline_.execution.safety;
  // The longest demonstration of each action: a run without a teacher
  // stops an action that runs far longer (default_timeout).
  for (auto& a : m.model.actions)
    for (const auto& d : demos)
      for (const auto& seg : d.segments)
        if (seg.action == a.name && d.features.fps > 0)
          a.demonstrated_s =
              std::max(a.demonstrated_s, (seg.last - seg.first + 1) / d.features.fps);
  // The motions beside the conditions, from the same segments: the
  // rehearsal and the dry runs below already move as the people did.
  if (!motion_learners().empty()) {
    m.motion_learners = motion_learners();
    m.motions = learn_motions(pipeline_, demos, m.motion_learners);
    for (const auto& mo : m.motions)
      spdlog::info("motion of {} learned by {} from {} segments{}{}", mo.name, mo.plugin,
                   mo.segments,
                   mo.held.empty() ? "" : " (of " + mo.held + ", which the hand carries)",
                   mo.follows.empty() ? "" : " (following " + mo.follows + " once let go)");
  }
  PluginPtr<Backend> backend;
  if (pipeline_.execution.rehearse && pipeline_.stage("backend")) {
    backend = make_backend("");
    RehearsalOptions ro;
    ro.motions = &m.motions;
    ro.motion_learners = &m.motion_learners;
    m.rehearsal = rehearse(m.model, demos, pipeline_, world(), *backend, ro);
    if (!m.rehearsal.supported) {
      spdlog::info(
          "rehearsal: backend '{}' cannot set up a demonstration's start; the conditions "
          "keep the demonstrations' values",
          pipeline_.stage("backend")->plugin);
      backend.reset();
    }
    for (const auto& s : m.rehearsal.stopped) spdlog::warn("rehearsal stopped: {}", s);
    for (const auto& c : m.rehearsal.changes)
      spdlog::info("rehearsal: {} {} {} {} -> [{}, {}] ({}; the robot's value {} in {})",
                   c.action.empty() ? "goal" : c.action, c.side, c.feature,
                   std::isnan(c.before.lo)
                       ? std::string("none")
                       : "[" + format_double(c.before.lo) + ", " + format_double(c.before.hi) + "]",
                   format_double(c.after.lo), format_double(c.after.hi), c.why,
                   format_double(c.value), c.demo);
    // Alg. 1's adjacency step again, as after every change of the ranges.
    if (!m.rehearsal.changes.empty()) learner().adapt_adjacent(m.model);
  }
  plan(m, demos, backend.get());
  return m;
}

void Session::plan(LearnedModel& m, const std::vector<Demonstration>& demos, Backend* backend) {
  // Without a backend that can dry-run, the learned order of G alone.
  const std::vector<GoalOrder> orders = backend
                                            ? goal_orders(m.model, demos, pipeline_)
                                            : std::vector<GoalOrder>{{"as learned", m.model.goal}};
  std::optional<std::string> first_error;
  bool planned = false;
  DryRunReport best;
  for (const auto& order : orders) {
    TaskModel model = m.model;
    model.goal = order.goal;
    BehaviorTree tree;
    try {
      tree = planner().build(model);
    } catch (const PlanningError& e) {
      if (!first_error) first_error = e.what();
      spdlog::info("dry run: G in the order {} cannot be planned: {}", order.name, e.what());
      continue;
    }
    DryRunReport run;
    if (backend) {
      LearnedModel trial = m;
      trial.model = model;
      trial.tree = tree;
      run = dry_run(trial, demos, pipeline_, world(), *backend, pipeline_.execution.max_ticks);
      spdlog::info("dry run: G in the order {} reaches the goal from {} of {} starts{}", order.name,
                   run.reached, run.starts,
                   run.failures.empty() ? "" : " (" + run.failures.front() + ")");
    }
    if (!planned || run.reached > best.reached) {
      planned = true;
      best = run;
      m.model.goal = model.goal;
      m.tree = std::move(tree);
      m.rehearsal.goal_order = order.name;
    }
    if (best.reached == best.starts) break;  // every dry run reaches the goal (or none to run)
  }
  if (!planned) {
    std::string ids;
    for (const auto& d : demos) ids += (ids.empty() ? "" : ", ") + d.id;
    throw UnplannedError(*first_error + " (start states S(d) in the order of " + ids + ")", m);
  }
  m.rehearsal.dry_run = best;
  if (best.starts > 0) {
    if (best.reached < best.starts)
      spdlog::warn(
          "dry run: the tree reaches its goal from {} of the {} demonstrations' starts "
          "(G in the order {}); the run will ask where it gets stuck",
          best.reached, best.starts, m.rehearsal.goal_order);
    else if (m.rehearsal.goal_order != "as learned")
      spdlog::info(
          "dry run: G in the order {}: only with it the tree reaches its goal from every "
          "demonstration's start",
          m.rehearsal.goal_order);
    for (const auto& f : best.failures) spdlog::info("dry run: {}", f);
  }
}

UnplannedError::UnplannedError(const std::string& what, LearnedModel model)
    : PlanningError(what), model_(std::make_shared<const LearnedModel>(std::move(model))) {}
UnplannedError::~UnplannedError() = default;

LearnedModel learn_or_keep_conditions(Session& session, const std::vector<Demonstration>& demos,
                                      const std::filesystem::path& dir,
                                      const std::function<void(const LearnedModel&)>& keep) {
  try {
    return session.learn(demos);
  } catch (const UnplannedError& e) {
    keep(e.model());
    throw PlanningError(std::string(e.what()) + "; the learned conditions are in " +
                        (dir / "conditions.yaml").string());
  }
}

ExecutionReport Session::execute(const LearnedModel& model, const ExecuteOptions& options) {
  auto backend = make_backend(options.scenario);
  const long max_ticks = options.max_ticks > 0 ? options.max_ticks : pipeline_.execution.max_ticks;
  LearnedModel attached;
  const LearnedModel* run = &model;
  if (!model.motions.empty()) {
    attached = model;
    attach_motions(attached);
    run = &attached;
  }
  // A robot that does not answer is a fault from the reset on.
  return tick_tree(
      pipeline_, world(), *run, *backend, [&] { backend->reset(options.seed); }, max_ticks,
      &options);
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
  collect([&] { session->motion_learners(); });
  if (pipeline.stage("teacher")) {
    collect([&] { session->make_teacher("", ""); });
    for (const auto& s : pipeline.scenarios)
      if (s.teacher && !s.teacher.IsNull()) collect([&] { session->make_teacher("", s.name); });
  }
  if (pipeline.stage("backend")) {
    collect([&] { session->make_backend(""); });
    for (const auto& s : pipeline.scenarios) collect([&] { session->make_backend(s.name); });
  }
  if (!errors.empty()) throw InputErrors(std::move(errors));
}

}  // namespace ilbert
