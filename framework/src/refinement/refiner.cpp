// The refinement engine's tick loop (paper §3.3, Figure 8B) and the model
// changes it commits; the questions are in dialogue.cpp.
#include <spdlog/spdlog.h>

#include <cmath>

#include "ilbert/bt_export.hpp"
#include "refinement/run.hpp"
#include "refinement/tree_queries.hpp"

namespace ilbert {

TeacherContext Refiner::Run::teacher_context() {
  TeacherContext ctx;
  ctx.view.poses = backend->observe(pipeline.entity_names());
  ctx.view.facts = backend->facts();
  ctx.view.time = backend->time();
  std::string seen;
  for (const auto& f : ctx.view.facts) seen += " " + f;
  spdlog::info("the user sees:{}", seen);
  ctx.demos = pipeline.stage("demos") ? &self.session_.demo_source() : nullptr;
  ctx.scratch_dir = self.store_.dir() / "extra_demos";
  return ctx;
}

void Refiner::Run::wait(double seconds) {
  const long n = std::lround(seconds / world->dt);
  for (long i = 0; i < n; ++i) backend->step(world->dt);
  tick += n;
  report.waited_s += seconds;
  world->observe(values, false);
}

bool Refiner::Run::undo(long revision, RefinementRecord& rec) {
  if (revision < 0 || !self.store_.undo(revision)) return false;
  report.records.push_back(self.store_.history().back());
  ++report.undone;
  if (rec.changes.empty() && rec.tree_before_xml.empty()) snapshot = model.model;
  follow.clear();
  rebuild_executor();
  return true;
}

RefinementRecord Refiner::Run::record(const std::string& failure, int action,
                                      const std::string& feature) {
  RefinementRecord r;
  r.failure = failure;
  r.action = action >= 0 ? model.model.actions.at(action).name : "";
  r.failed_feature = feature;
  r.feature_names = model.model.features;
  r.feature_values = values;
  r.scenario = options.scenario;
  r.seed = options.seed;
  r.tick = tick;
  return r;
}

void Refiner::Run::adapt_set(ConditionSet& set, const std::string& action, const std::string& side,
                             RefinementRecord& rec) {
  adapt_where(set, action, side, rec, [](const Condition&) { return true; });
}

int Refiner::Run::adapt_failing_check(int x, NodeId check, RefinementRecord& rec,
                                      bool on_approach) {
  std::set<int> failing;
  refine::failing_features(model.tree, check, values, failing);
  ActionModel& a = model.model.actions[x];
  return adapt_where(
      a.post, a.name, "post", rec, [&](const Condition& c) { return failing.count(c.feature) > 0; },
      on_approach);
}

void Refiner::Run::diff_sets(const ConditionSet& was, const ConditionSet& now,
                             const std::string& action, const std::string& side,
                             const std::vector<std::string>& features,
                             std::vector<RangeChange>& out) {
  for (const auto& c : now) {
    const Condition* old = find_condition(was, c.feature);
    if (old && !(old->range == c.range))
      out.push_back(RangeChange{action, side, features[c.feature], old->range, c.range});
  }
}

void Refiner::Run::adapt_pre(int action, RefinementRecord& rec) {
  ActionModel& a = model.model.actions[action];
  adapt_where(
      a.pre, a.name, "pre", rec,
      [&](const Condition& c) { return !guard_range(a, c).contains(values[c.feature]); }, true);
}

double Refiner::Run::margin_for(const Condition& c) const {
  const double v = values[c.feature];
  const double m = motion.empty() ? 0.0 : motion[c.feature];
  const bool approaching = (v > c.range.hi && m < 0) || (v < c.range.lo && m > 0);
  return approaching ? 0.0 : self.options_.epsilon;
}

void Refiner::Run::commit(RefinementRecord rec) {
  self.session_.learner().adapt_adjacent(model.model);
  sync_tree_ranges(model.tree, model.model);
  std::vector<RangeChange> changes;
  for (const auto& c : rec.changes)
    if (c.before == c.after) changes.push_back(c);  // a check added to the tree, not a range
  const auto& f = model.model.features;
  for (const auto& was : snapshot.actions)
    if (const ActionModel* now = model.model.find_action(was.name)) {
      diff_sets(was.pre, now->pre, was.name, "pre", f, changes);
      diff_sets(was.post, now->post, was.name, "post", f, changes);
    }
  diff_sets(snapshot.goal, model.model.goal, "", "goal", f, changes);
  // Table 4 counts every change: the dialogue's (asked for or followed) and
  // what Alg. 1's adjacency step propagated from it, in its own column.
  // G is the last action's post-condition (Alg. 1): one change, not two.
  auto same_range = [](const RangeChange& a, const RangeChange& b) {
    return a.action == b.action && a.side == b.side && a.feature == b.feature;
  };
  auto mirrors_post_in = [](const std::vector<RangeChange>& in, const RangeChange& g) {
    for (const auto& c : in)
      if (c.side == "post" && c.feature == g.feature) return true;
    return false;
  };
  const ChangeTable::Kind kind =
      rec.resolution == "follow_confirmed" ? ChangeTable::Kind::Followed : ChangeTable::Kind::Asked;
  for (const auto& c : rec.changes)
    if (c.side != "goal" || !mirrors_post_in(rec.changes, c)) report.table.add(c, kind);
  for (const auto& c : changes) {
    if (c.before == c.after || (c.side == "goal" && mirrors_post_in(changes, c))) continue;
    bool asked = false;
    for (const auto& d : rec.changes) asked = asked || same_range(c, d);
    if (!asked) report.table.add(c, ChangeTable::Kind::Propagated);
  }
  rec.changes = std::move(changes);
  for (auto& a : rec.added_actions)
    if (const ActionModel* now = model.model.find_action(a.name)) a = *now;
  if (!rec.tree_after_xml.empty())
    rec.tree_after_xml = to_btcpp_xml(model.tree, model.model.features, names_of(model.model));
  count_exchange(rec);
  self.store_.commit(rec);
  report.records.push_back(self.store_.history().back());
  answers.committed(dialogue, report.records.back().revision);
  rebuild_executor();
}

void Refiner::Run::rebuild_executor() {
  if (executor) executor->halt(*runner);
  turns.reset();  // a changed model: what ran before says nothing of it
  executor = std::make_unique<TreeExecutor>(model.tree, world->features.size(),
                                            pipeline.execution.tick_hz);
  runner->remap(backend_indices(model.model, pipeline));
}

int Refiner::Run::followed_feature(const TickReport& rep, int was_running,
                                   const std::vector<double>& before) const {
  return follow.followed(
      rep, was_running, model.tree, values, before,
      [&](int f) { return refine::moves_with_robot(pipeline, model.model, follow.action(), f); },
      self.options_.epsilon);
}

bool Refiner::Run::follow_motion(int feature) {
  snapshot = model.model;
  dialogue_so_far.clear();
  ++dialogue;
  ActionModel& a = model.model.actions[follow.action()];
  RefinementRecord rec = record("pre_condition", follow.action(), model.model.features[feature]);
  if (adapt_where(a.pre, a.name, "pre", rec,
                  [&](const Condition& c) { return c.feature == feature; }) == 0)
    return false;
  rec.resolution = "follow_confirmed";
  ++report.followed;
  commit(rec);
  return true;
}

bool Refiner::Run::retry(int action) {
  Status st = runner->start(action);
  for (int i = 0; i < 20000 && st == Status::Running; ++i) {
    backend->step(world->dt);
    st = runner->update(action);
  }
  return st == Status::Success;
}

Refiner::Refiner(Session& session, ModelStore& store, Teacher& teacher, RefineOptions options)
    : session_(session), store_(store), teacher_(teacher), options_(options) {}

Refiner::~Refiner() = default;

RefinementReport Refiner::execute(const ExecuteOptions& options) {
  Run run(*this, options);
  const Pipeline& p = session_.pipeline();
  run.backend = session_.make_backend(options.scenario);
  run.world = std::make_unique<ExecutionWorld>(p, session_.world(), run.model.model, *run.backend);
  run.runner = std::make_unique<BackendRunner>(*run.backend, run.world->to_backend, run.model.model,
                                               p, run.report.execution);
  if (!session_.motion_learners().empty() || !run.model.motions.empty()) {
    session_.attach_motions(run.model);
    run.runner->use_motions(&run.model.motions, &run.model.motion_learners);
  }
  if (options.on_motion) run.runner->on_motion(options.on_motion);
  run.rebuild_executor();
  run.values.assign(run.world->features.size(), 0.0);
  run.motion.assign(run.values.size(), 0.0);
  const long max_ticks = options.max_ticks > 0 ? options.max_ticks : p.execution.max_ticks;
  const long settle = options_.settle_ticks > 0 ? options_.settle_ticks : run.world->settle_ticks();
  const long livelock_window = std::lround(options_.livelock_s / run.world->dt);
  run.turns = refine::TakingTurns(livelock_window, options_.livelock_returns);

  long failing = 0;
  int last_succeeded = -1;
  Status status = Status::Running;
  TickReport last;
  int changes = 0;
  int running = -1;                 // the action running after the previous tick
  std::vector<double> before_tick;  // the features at the previous tick
  try {
    run.backend->reset(options.seed);  // a robot that does not answer is a fault from here on
    run.world->started();
    for (; run.tick < max_ticks; ++run.tick) {
      before_tick = run.values;
      run.world->observe(run.values, true);
      run.world->check_safety();  // before the tree: a guard halts whatever the tree would do
      status = run.executor->tick(run.values.data(), *run.runner);
      last = run.executor->last_tick();
      run.decorators.add(last, run.executor->tree());
      run.all_decorators.add(last, run.executor->tree());
      const int was_running = running;
      running = last.running_action;
      if (run.tick > 0 && (was_running >= 0 || running >= 0))
        for (size_t f = 0; f < run.values.size(); ++f)
          if (run.values[f] != before_tick[f]) run.motion[f] = run.values[f] - before_tick[f];
      if (options.on_step) options.on_step(*run.backend);
      if (options.on_tick) options.on_tick(last, run.values);
      ++run.report.execution.ticks;
      if (last.succeeded_action >= 0) last_succeeded = last.succeeded_action;
      if (last.running_action >= 0 && last.running_action != last_succeeded) last_succeeded = -1;
      if (status == Status::Success) break;
      if (last.running_action >= 0 && last.running_action != run.follow.action())
        run.follow.clear();
      if (status == Status::Failure) {
        const int f = run.followed_feature(last, was_running, before_tick);
        if (f >= 0 && run.follow_motion(f)) {
          running = was_running;  // the action goes on: tick the widened guard at once
          continue;
        }
      }
      failing = status == Status::Failure ? failing + 1 : 0;
      // Running, but taking turns between two actions without end: asked
      // about like a failure (docs/refinement.md, the livelock rule).
      bool livelock = false, breaks = false;
      if (options_.livelock_returns > 0) {
        // A livelock whose tree fails on a guard on the way back is asked
        // about when that guard fails next (breaks); one that never fails,
        // at the tick that went back (livelock).
        breaks = run.turns.breaks(last);
        livelock = run.turns.tick(run.tick, last, was_running) && run.turns.last().broke < 0;
      }
      if (failing >= settle || livelock || breaks) {
        // The dialogue is about the values the tree failed on: nothing moved
        // since this tick's observation, and observing again would draw new
        // tracking noise (observation_noise), a value back inside the range
        // that no answer could change.
        if (changes >= options_.max_changes) {
          run.report.gave_up = true;
          break;
        }
        const size_t before = run.report.records.size();
        bool fixed = true;
        try {
          run.livelock_note.clear();
          run.decorator_note.clear();
          if (!run.decorators.empty())
            run.decorator_note =
                "Before this, " + run.decorators.describe() +
                ": a decorator in bt.xml, which I do not change; if it is too tight, edit it. ";
          run.decorators.clear();
          if (breaks) {
            const auto& back = run.turns.last();
            run.livelock_note = "I keep going back to " +
                                run.model.model.actions[back.action].name + " when this fails (" +
                                std::to_string(run.turns.count()) + " times). ";
          }
          fixed = livelock ? run.resolve_livelock(run.turns.last(), run.turns.count(),
                                                  options_.livelock_s)
                           : run.resolve_failure(last, last_succeeded);
        } catch (const Run::Restart&) {
          // The user took an answer back: tick the model as it is now. A
          // dialogue started over counts like a change (max_changes).
          if (run.report.records.size() == before) ++changes;
        }
        changes += static_cast<int>(run.report.records.size() - before);
        if (!fixed) {
          run.report.unresolved = run.dialogue_so_far;
          break;
        }
        failing = 0;
        last_succeeded = -1;
        continue;  // the world has not moved: tick the changed tree at once
      }
      run.backend->step(run.world->dt);
    }
    run.executor->halt(*run.runner);
    run.world->finish(run.report.execution, status, run.values);
  } catch (const ExecutionFault& fault) {
    // A fault is no failure of the model: no dialogue, the robot stops.
    stop_on_fault(*run.executor, *run.runner, *run.world, fault, run.values, run.report.execution);
    return std::move(run.report);
  }
  if (!run.stopped.empty())
    run.report.execution.failure = run.stopped;
  else if (status == Status::Failure)
    run.report.execution.failure =
        describe_failure(*run.executor, last, run.values, run.model.model);
  else if (status == Status::Running && !run.report.unresolved.empty())
    run.report.execution.failure = "stopped in a livelock that no answer resolved";
  else if (status == Status::Running)
    run.report.execution.failure = "out of ticks (" + std::to_string(max_ticks) + ")";
  else if (!run.report.execution.success)
    run.report.execution.failure = "the tree reached its goal but the success check failed";
  if (!run.report.execution.failure.empty() && !run.all_decorators.empty())
    run.report.execution.failure = run.all_decorators.describe() +
                                   " (a decorator of the tree, not a learned condition); then " +
                                   run.report.execution.failure;
  return std::move(run.report);
}

}  // namespace ilbert
