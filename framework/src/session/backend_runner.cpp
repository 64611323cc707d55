#include "session/backend_runner.hpp"

#include "ilbert/bt_export.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ilbert {

BackendRunner::BackendRunner(Backend& backend, std::vector<int> to_backend, const TaskModel& model,
                             const Pipeline& pipeline, ExecutionReport& report)
    : backend_(backend),
      to_backend_(std::move(to_backend)),
      model_(model),
      pipeline_(pipeline),
      report_(report) {}

Status BackendRunner::start(int action) {
  report_.actions_started.push_back(model_.actions.at(action).name);
  spdlog::info("start {}", model_.actions.at(action).name);
  if (started_.size() <= static_cast<size_t>(action)) started_.resize(action + 1, 0.0);
  started_[action] = backend_.time();
  if (action != streak_action_) {
    streak_action_ = action;
    streak_starts_ = 0;
    streak_spent_ = 0.0;
    streak_planned_ = 0.0;
  }
  ++streak_starts_;
  streak_running_ = true;
  const int b = to_backend_.at(action);
  Trajectory planned{model_.actions.at(action).name, "", "", "", {}};
  const Status s = motions_ && motion_learners_ ? start_action(backend_, b, pipeline_, *motions_,
                                                               *motion_learners_, &planned)
                                                : backend_.start(b);
  streak_planned_ = std::max(streak_planned_, planned.duration());
  if (on_motion_) on_motion_(planned);
  if (s != Status::Running) ended(action);
  return s;
}

void BackendRunner::ended(int action) {
  if (action != streak_action_ || !streak_running_) return;
  streak_running_ = false;
  streak_spent_ += backend_.time() - started_[action];
}

Status BackendRunner::update(int action) {
  const ActionSpec& spec = pipeline_.actions.at(to_backend_.at(action));
  const double ran =
      static_cast<size_t>(action) < started_.size() ? backend_.time() - started_[action] : 0.0;
  if (spec.timeout && ran > *spec.timeout) {
    halt(action);
    throw ExecutionFault(ExecutionFault::Kind::Timeout,
                         "action " + spec.name + " did not end within its timeout of " +
                             format_double(*spec.timeout) + " s (" + spec.where.str() +
                             "); halted after " + format_double(ran) + " s");
  }
  if (default_timeouts_ && !spec.timeout && action == streak_action_) {
    const ActionModel& am = model_.actions.at(action);
    const double limit = std::max(default_timeout(am), 3.0 * streak_planned_);
    const double total = streak_spent_ + ran;
    if (limit > 0 && total > limit) {
      halt(action);
      throw ExecutionFault(
          ExecutionFault::Kind::Timeout,
          "action " + spec.name + " ran " + format_double(std::round(total * 10) / 10) +
              " s over " + std::to_string(streak_starts_) +
              " starts without another action starting; its default timeout is " +
              format_double(limit) + " s (3 times its longest demonstration, " +
              format_double(std::round(am.demonstrated_s * 100) / 100) + " s" +
              (streak_planned_ > 0
                   ? ", or its planned motion, " +
                         format_double(std::round(streak_planned_ * 100) / 100) + " s,"
                   : ",") +
              " at least 10 s; a `timeout` of the action sets another); halted");
    }
  }
  const Status s = backend_.update(to_backend_.at(action));
  if (s != Status::Running) ended(action);
  return s;
}

void BackendRunner::halt(int action) {
  report_.halted.push_back(model_.actions.at(action).name);
  spdlog::info("halt {}", model_.actions.at(action).name);
  ended(action);  // halted short of its end: its time counts
  backend_.halt(to_backend_.at(action));
}

std::vector<int> backend_indices(const TaskModel& model, const Pipeline& pipeline) {
  std::vector<int> out;
  for (const auto& a : model.actions) {
    int idx = pipeline.action_index(a.name);
    if (idx < 0)
      throw InputError(SourceLocation{pipeline.file.string()},
                       "the model's action '" + a.name + "' is not an action of this pipeline");
    out.push_back(idx);
  }
  return out;
}

namespace {

std::vector<std::string> guard_features(const Pipeline& p) {
  std::vector<std::string> out;
  for (const auto& g : p.execution.safety) out.push_back(g.feature);
  return out;
}

std::vector<FeatureSpec> specs_named(const Pipeline& p, const std::vector<std::string>& names) {
  std::vector<FeatureSpec> out;
  for (const auto& name : names) {
    int i = p.feature_index(name);
    if (i < 0)
      throw InputError(SourceLocation{p.file.string()},
                       "the model's feature '" + name + "' is not in this pipeline");
    out.push_back(p.features[i]);
  }
  return out;
}

}  // namespace

ExecutionWorld::ExecutionWorld(const Pipeline& p, const World* world, const TaskModel& model,
                               Backend& b)
    : pipeline(p),
      backend(b),
      to_backend(backend_indices(model, p)),
      entities(p.entity_names()),
      features(specs_named(p, model.features), entities, world),
      checks(specs_named(p, p.execution.success_features), entities, world),
      guards(specs_named(p, guard_features(p)), entities, world),
      dt(1.0 / p.execution.tick_hz),
      guard_values_(p.execution.safety.size()) {}

void ExecutionWorld::observe(std::vector<double>& out, bool advance) {
  PoseFrame frame = backend.observe(entities);
  const std::vector<Pose>* before = previous_.empty() ? nullptr : &previous_;
  features.compute_frame(frame.poses, before, dt, out.data());
  if (!guard_values_.empty()) guards.compute_frame(frame.poses, before, dt, guard_values_.data());
  if (advance) previous_ = frame.poses;
}

void ExecutionWorld::check_safety() const {
  for (size_t i = 0; i < guard_values_.size(); ++i) {
    const SafetyGuard& g = pipeline.execution.safety[i];
    // A missing value (NaN) is outside every range: an unseen hand is not a safe hand.
    if (g.range.contains(guard_values_[i])) continue;
    throw ExecutionFault(ExecutionFault::Kind::Safety,
                         "safety guard '" + g.name + "' fired: " + g.feature + " = " +
                             format_double(guard_values_[i]) + " outside [" +
                             format_double(g.range.lo) + ", " + format_double(g.range.hi) + "] (" +
                             g.where.str() + ")",
                         g.name);
  }
}

void stop_on_fault(TreeExecutor& executor, ActionRunner& runner, ExecutionWorld& world,
                   const ExecutionFault& fault, std::vector<double>& values,
                   ExecutionReport& report) {
  spdlog::error("stopping the run: {}", fault.what());
  try {
    executor.halt(runner);
  } catch (const std::exception& e) {  // a dead backend cannot confirm the halt
    spdlog::error("halt after the fault failed too: {}", e.what());
  }
  bool finished = false;
  if (fault.kind() != ExecutionFault::Kind::Backend) {
    try {
      world.finish(report, Status::Failure, values);
      finished = true;
    } catch (const std::exception& e) {
      spdlog::error("no final state after the fault: {}", e.what());
    }
  }
  if (!finished) {
    report.status = Status::Failure;
    report.check = false;
    report.success = false;
    try {
      report.seconds = world.elapsed();
    } catch (const std::exception&) {
    }
  }
  report.failure = fault.what();
  report.fault = fault_kind_name(fault.kind());
  report.safety_guard = fault.guard();
}

long ExecutionWorld::settle_ticks() const {
  return std::max<long>(1, std::lround(pipeline.execution.tick_hz));
}

void ExecutionWorld::finish(ExecutionReport& report, Status status, std::vector<double>& values) {
  for (long t = 0; t < settle_ticks(); ++t) backend.step(dt);  // let released objects come to rest
  report.status = status;
  report.seconds = elapsed();
  report.feature_names.clear();
  for (const auto& n : features.names()) report.feature_names.push_back(n);
  observe(values, false);
  report.final_features = values;
  PoseFrame frame = backend.observe(entities);
  std::vector<double> check_values(checks.size());
  checks.compute_frame(frame.poses, nullptr, dt, check_values.data());
  bool ok = true;
  for (size_t i = 0; i < pipeline.execution.success.size(); ++i)
    ok = ok && pipeline.execution.success[i].range.contains(check_values[i]);
  report.check = ok;  // vacuously true without a declared check
  report.success = status == Status::Success && report.check;
  report.disturbances = backend.disturbances();
}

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

ExecutionReport tick_tree(const Pipeline& pipeline, const World* world_file,
                          const LearnedModel& model, Backend& backend,
                          const std::function<void()>& start, long max_ticks,
                          const ExecuteOptions* hooks) {
  ExecutionReport report;
  ExecutionWorld world(pipeline, world_file, model.model, backend);
  TreeExecutor executor(model.tree, world.features.size(), pipeline.execution.tick_hz);
  BackendRunner runner(backend, world.to_backend, model.model, pipeline, report);
  runner.use_default_timeouts();  // no teacher here to resolve an action that never succeeds
  runner.use_motions(&model.motions, &model.motion_learners);
  if (hooks && hooks->on_motion) runner.on_motion(hooks->on_motion);
  // A failed root with no action running means the world only changes by
  // itself (an object still falling): wait this long before calling it stuck.
  const long settle_ticks = world.settle_ticks();
  std::vector<double> values(world.features.size());
  long failing = 0;
  Status status = Status::Running;
  TickReport last;
  DecoratorFailures decorators;
  try {
    start();
    world.started();
    for (long t = 0; t < max_ticks; ++t) {
      world.observe(values, true);
      world.check_safety();  // before the tree: a guard halts whatever the tree would do
      status = executor.tick(values.data(), runner);
      last = executor.last_tick();
      decorators.add(last, executor.tree());
      if (hooks && hooks->on_step) hooks->on_step(backend);
      if (hooks && hooks->on_tick) hooks->on_tick(last, values);
      ++report.ticks;
      if (status == Status::Success) break;
      failing = status == Status::Failure ? failing + 1 : 0;
      if (failing >= settle_ticks) break;
      backend.step(world.dt);
    }
    executor.halt(runner);
    world.finish(report, status, values);
  } catch (const ExecutionFault& fault) {
    stop_on_fault(executor, runner, world, fault, values, report);
    return report;
  }
  if (status == Status::Failure)
    report.failure = describe_failure(executor, last, values, model.model);
  else if (status == Status::Running)
    report.failure =
        "out of ticks (" + std::to_string(max_ticks) + ") with an action still running";
  else if (!report.success)
    report.failure = "the tree reached its goal but the success check failed";
  if (!report.failure.empty() && !decorators.empty())
    report.failure = decorators.describe() +
                     " (a decorator of the tree, not a learned condition); then " + report.failure;
  return report;
}

}  // namespace ilbert
