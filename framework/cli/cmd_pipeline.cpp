// ilbert learn | execute | run
#include <algorithm>
#include <cmath>
#include <sstream>

#include "commands.hpp"
#include "ilbert/files.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/session.hpp"

namespace ilbert::cli {

namespace fs = std::filesystem;

namespace {

nlohmann::json model_summary(const LearnedModel& m) {
  nlohmann::json actions = nlohmann::json::array();
  for (const auto& a : m.model.actions) actions.push_back(a.name);
  nlohmann::json adapted = nlohmann::json::array();
  for (const auto& c : m.rehearsal.changes)
    adapted.push_back({{"action", c.action},
                       {"side", c.side},
                       {"feature", c.feature},
                       {"before", {c.before.lo, c.before.hi}},
                       {"after", {c.after.lo, c.after.hi}},
                       {"robot_value",
                        std::isfinite(c.value) ? nlohmann::json(c.value) : nlohmann::json(nullptr)},
                       {"demonstration", c.demo},
                       {"why", c.why}});
  nlohmann::json motions = nlohmann::json::array();
  for (const auto& mo : m.motions)
    motions.push_back({{"name", mo.name}, {"plugin", mo.plugin}, {"segments", mo.segments}});
  return {{"actions", actions},
          {"motions", motions},
          {"tree_nodes", m.tree.compacted().size()},
          {"demonstrations", m.model.starts.size()},
          {"rehearsal",
           {{"supported", m.rehearsal.supported},
            {"rehearsed", m.rehearsal.rehearsed},
            {"stopped", m.rehearsal.stopped},
            {"adapted", adapted}}},
          {"goal_order", m.rehearsal.goal_order},
          {"dry_run",
           {{"starts", m.rehearsal.dry_run.starts},
            {"reached", m.rehearsal.dry_run.reached},
            {"failures", m.rehearsal.dry_run.failures}}}};
}

// A learn whose conditions no tree can be planned from still writes them
// (conditions.yaml, no bt.xml) for inspection; the error says where.
LearnedModel learn_or_keep_conditions(Session& session, const std::vector<Demonstration>& demos,
                                      const fs::path& dir) {
  try {
    return session.learn(demos);
  } catch (const UnplannedError& e) {
    save_conditions(e.model(), dir);
    throw PlanningError(std::string(e.what()) + "; the learned conditions are in " +
                        (dir / "conditions.yaml").string());
  }
}

std::string human_model(const std::string& task, size_t recordings, const LearnedModel& m) {
  std::ostringstream h;
  h << task << ": " << recordings << " demonstrations -> " << m.model.actions.size()
    << " actions (";
  for (size_t i = 0; i < m.model.actions.size(); ++i)
    h << (i ? ", " : "") << m.model.actions[i].name;
  h << "), tree of " << m.tree.compacted().size() << " nodes\n";
  if (!m.rehearsal.changes.empty())
    h << "adapted to the robot (rehearsal of " << m.rehearsal.rehearsed
      << " demonstrations): " << m.rehearsal.changes.size() << " ranges (-v lists them)\n";
  return h.str();
}

nlohmann::json execution_summary(const ExecutionReport& r) {
  nlohmann::json features = nlohmann::json::object();  // the state the run ended in
  for (std::size_t i = 0; i < r.feature_names.size() && i < r.final_features.size(); ++i)
    features[r.feature_names[i]] = std::isfinite(r.final_features[i])
                                       ? nlohmann::json(r.final_features[i])
                                       : nlohmann::json(nullptr);
  return {{"success", r.success},
          {"tree_status", status_name(r.status)},
          {"check", r.check},
          {"ticks", r.ticks},
          {"seconds", r.seconds},
          {"actions_started", r.actions_started},
          {"halted", r.halted},
          {"failure", r.failure},
          {"fault", r.fault.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.fault)},
          {"safety_guard",
           r.safety_guard.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.safety_guard)},
          {"final_features", features}};
}

std::string human_execution(const ExecutionReport& r) {
  std::ostringstream s;
  if (r.success)
    s << "task done";
  else if (!r.fault.empty())  // stopped by the fault, not by the tree: no verdict, no check
    s << "task NOT done: stopped by a " << r.fault << " fault"
      << (r.safety_guard.empty() ? "" : " (safety guard '" + r.safety_guard + "')");
  else  // say which half of the success rule failed: the tree's verdict, the check, or both
    s << "task NOT done (tree " << status_name(r.status) << ", ground-truth check "
      << (r.check ? "holds" : "failed") << ")";
  s << " after " << r.ticks << " ticks (" << r.seconds << " s of robot time); actions:";
  // A reactive tree that keeps restarting one action (or two in turn) would
  // print thousands of names: runs of a repeated pattern are written once
  // with a count ("grasp_trash move_to_trashcan x412"); --json has them all.
  const auto& acts = r.actions_started;
  for (std::size_t i = 0; i < acts.size();) {
    std::size_t best_len = 1, best_reps = 1;
    for (std::size_t len = 1; len <= 2 && i + len <= acts.size(); ++len) {
      std::size_t reps = 1;
      while (i + (reps + 1) * len <= acts.size() &&
             std::equal(acts.begin() + i, acts.begin() + i + len, acts.begin() + i + reps * len))
        ++reps;
      if (reps > 1 && reps * len > best_reps * best_len) best_len = len, best_reps = reps;
    }
    for (std::size_t k = 0; k < best_len; ++k) s << " " << acts[i + k];
    if (best_reps > 1) s << " x" << best_reps;
    i += best_len * best_reps;
  }
  if (!r.failure.empty()) s << "\n  why: " << r.failure;
  return s.str();
}

std::string human_refinement(const RefinementReport& r) {
  std::ostringstream s;
  s << human_execution(r.execution) << "\n  " << r.questions << " questions, " << r.table.pre_total
    << " pre-condition and " << r.table.post_total << " post-condition changes";
  if (r.table.followed_total > 0 || r.table.propagated_total > 0)
    s << " (" << r.table.followed_total << " of them widened along a confirmed action's motion, "
      << r.table.propagated_total << " by the adjacency step)";
  if (r.table.retries_total > 0) s << ", " << r.table.retries_total << " actions run again";
  for (const auto& rec : r.records) {
    s << "\n    " << rec.failure << (rec.action.empty() ? "" : " of " + rec.action) << " -> "
      << rec.resolution;
    for (const auto& c : rec.changes)
      s << "\n      " << (c.action.empty() ? "goal" : c.action) << "." << c.side << "." << c.feature
        << ": [" << c.before.lo << ", " << c.before.hi << "] -> [" << c.after.lo << ", "
        << c.after.hi << "]";
  }
  return s.str();
}

/// Executes the model folder with the teacher if there is one (--teacher or
/// stages.teacher) and without help otherwise; prints the summary.
int execute_model(const Options& opts, Session& session, const fs::path& model_dir,
                  const std::string& teacher_name, bool no_teacher, const ExecuteOptions& eo,
                  nlohmann::json summary, const std::string& human_prefix) {
  ModelStore store = ModelStore::open(model_dir, session.pipeline());
  const bool with_teacher =
      !no_teacher && (!teacher_name.empty() || session.pipeline().stage("teacher"));
  std::string human;
  bool ok = false;
  if (with_teacher) {
    auto teacher = session.make_teacher(teacher_name, eo.scenario);
    Refiner refiner(session, store, *teacher);
    RefinementReport r = refiner.execute(eo);
    summary["execution"] = execution_summary(r.execution);
    summary["changes"] = change_table_json(r.table);
    summary["questions"] = r.questions;
    summary["followed"] = r.followed;
    summary["refinements"] = r.records.size();
    summary["gave_up"] = r.gave_up;
    human = human_refinement(r);
    ok = r.execution.success;
  } else {
    ExecutionReport r = session.execute(store.model(), eo);
    summary["execution"] = execution_summary(r);
    human = human_execution(r);
    ok = r.success;
  }
  summary["ok"] = ok;
  summary["model"] = model_dir.string();
  summary["revision"] = store.model().revision;
  emit(opts, summary, human_prefix + human + "\nmodel: " + model_dir.string());
  return ok ? kOk : kTaskFailed;
}

}  // namespace

void register_learn(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand("learn", "Learn conditions and a Behavior Tree from recordings");
  struct Args {
    std::string pipeline, demos, out;
    bool force = false, wait = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file")->required();
  cmd->add_option("--demos", a->demos, "Folder of recordings")->required();
  cmd->add_option("--out", a->out, "Model folder to write (new or empty)")->required();
  cmd->add_flag("--force", a->force,
                "Replace the model (and its history) of an earlier learn in --out");
  cmd->add_flag("--wait", a->wait, "Wait for another command changing the model folder");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a]() -> int {
      confine_writes({a->out, staging_folder(a->out)});  // the new model is written beside
      auto registry = load_registry(opts);
      TerminalProgress progress(opts);
      Session session(load_pipeline(a->pipeline, registry.get()), *registry, progress);
      FolderLock lock(a->out, a->wait);
      // The old model stays until the new one is swapped in whole: a learn
      // refused, failed or killed on the way keeps it with its history.
      check_out_dir(a->out, OutKind::Model, a->force, "learn");
      sweep_staging(a->out);  // of a learn killed before its swap; the lock is ours
      auto recordings = find_recordings(a->demos);
      if (static_cast<int>(recordings.size()) < session.pipeline().demos_per_participant)
        throw InputError(SourceLocation{a->demos},
                         std::to_string(recordings.size()) +
                             " demonstrations; the pipeline asks for at least " +
                             std::to_string(session.pipeline().demos_per_participant) +
                             " (demonstrations.per_participant)");
      LearnedModel m;
      try {
        m = session.learn(session.prepare_all(recordings));
      } catch (const UnplannedError& e) {
        replace_folder(a->out, lock, [&](const fs::path& s) { save_conditions(e.model(), s); });
        throw PlanningError(std::string(e.what()) + "; the learned conditions are in " +
                            (fs::path(a->out) / "conditions.yaml").string());
      }
      replace_folder(a->out, lock, [&](const fs::path& s) { save_model(m, s); });
      nlohmann::json j = model_summary(m);
      j["ok"] = true;
      j["model"] = a->out;
      emit(opts, j,
           human_model(session.pipeline().task, recordings.size(), m) + "model: " + a->out);
      return kOk;
    };
  });
}

void register_execute(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "execute",
      "Run a learned model's tree on the pipeline's backend, refining it with a teacher");
  struct Args {
    std::string pipeline, model, scenario, teacher;
    std::uint64_t seed = 1;
    bool list = false, no_teacher = false, undo = false, wait = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file")->required();
  cmd->add_option("--model", a->model, "Model folder (from learn or run); refinements go there");
  cmd->add_option("--scenario", a->scenario, "A scenario declared in the pipeline");
  cmd->add_option("--seed", a->seed, "Seed of the start state")->check(seed_range());
  cmd->add_option("--teacher", a->teacher,
                  "Teacher plugin answering the refinement dialogue (default: stages.teacher)");
  cmd->add_flag("--no-teacher", a->no_teacher, "Run without help: stop at the first failure");
  cmd->add_flag("--undo", a->undo, "Undo the model's last confirmed change and exit");
  cmd->add_flag("--list-scenarios", a->list, "List the pipeline's scenarios and exit");
  cmd->add_flag("--wait", a->wait, "Wait for another command changing the model folder");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a]() -> int {
      auto registry = load_registry(opts);
      Pipeline p = load_pipeline(a->pipeline, registry.get());
      if (a->list) {
        nlohmann::json list = nlohmann::json::array();
        std::string human;
        for (const auto& s : p.scenarios) {
          list.push_back({{"name", s.name}, {"description", s.description}});
          human += s.name + "  " + s.description + "\n";
        }
        emit(opts, {{"ok", true}, {"scenarios", list}},
             human.empty() ? "no scenarios declared" : human);
        return kOk;
      }
      if (a->model.empty())
        throw InputError("execute: --model DIR is required (or --list-scenarios)");
      confine_writes({a->model});
      if (!fs::is_directory(a->model))
        throw InputError(SourceLocation{a->model}, "not a model folder");
      FolderLock lock(a->model, a->wait);
      TerminalProgress progress(opts);
      Session session(p, *registry, progress);
      if (a->undo) {
        ModelStore store = ModelStore::open(a->model, session.pipeline());
        const bool undone = store.undo_last();
        emit(opts, {{"ok", undone}, {"revision", store.model().revision}, {"model", a->model}},
             undone ? "undid the last change; model at revision " +
                          std::to_string(store.model().revision)
                    : "nothing to undo");
        return undone ? kOk : kTaskFailed;
      }
      ExecuteOptions eo;
      eo.scenario = a->scenario;
      eo.seed = a->seed;
      return execute_model(opts, session, a->model, a->teacher, a->no_teacher, eo,
                           nlohmann::json::object(), "");
    };
  });
}

void register_run(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "run", "The whole pipeline: demonstrations -> learning -> execution (with refinement)");
  struct Args {
    std::string pipeline, out, scenario, profile, teacher, motions;
    std::uint64_t seed = 1;
    int participants = 1;
    bool no_teacher = false, force = false, wait = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file")->required();
  cmd->add_option("--out", a->out,
                  "Output folder, new or empty (recordings/ and model/ inside); default out/TASK");
  cmd->add_option("--motions", a->motions,
                  "learned (or a motion_learner's name): every action whose motion can be "
                  "learned follows the motion learned from the demonstrations; primitive: none "
                  "does (default: the pipeline's `motion:`s)");
  cmd->add_flag("--force", a->force, "Replace the recordings and model of an earlier run in --out");
  cmd->add_option("--scenario", a->scenario, "Execute in this scenario");
  cmd->add_option("--seed", a->seed, "Seed of the demonstrations and of the start state")
      ->check(seed_range());
  cmd->add_option("--profile", a->profile, "Participant profile of the demo source");
  cmd->add_option("--participants", a->participants, "Participants to learn from")
      ->check(positive_count());
  cmd->add_option("--teacher", a->teacher,
                  "Teacher plugin answering the refinement dialogue (default: stages.teacher)");
  cmd->add_flag("--no-teacher", a->no_teacher, "Execute without help");
  cmd->add_flag("--wait", a->wait, "Wait for another command changing the model folder");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a]() -> int {
      auto registry = load_registry(opts);
      TerminalProgress progress(opts);
      Pipeline loaded = load_pipeline(a->pipeline, registry.get());
      apply_motions_option(loaded, a->motions, *registry);
      Session session(std::move(loaded), *registry, progress);
      const Pipeline& p = session.pipeline();
      const fs::path out = a->out.empty() ? fs::path("out") / p.task : fs::path(a->out);
      confine_writes({out});
      prepare_out_dir(out, OutKind::Run, a->force, "run");
      DemoRequest req;
      req.out_dir = out / "recordings";
      req.participants = a->participants;
      req.demos_per_participant = p.demos_per_participant;
      req.seed = a->seed;
      req.profile = a->profile;
      auto recordings = session.make_demos(req);
      LearnedModel m =
          learn_or_keep_conditions(session, session.prepare_all(recordings), out / "model");
      FolderLock lock(out / "model", a->wait);
      save_model(m, out / "model");
      ExecuteOptions eo;
      eo.scenario = a->scenario;
      eo.seed = a->seed;
      nlohmann::json summary = model_summary(m);
      summary["recordings"] = (out / "recordings").string();
      return execute_model(opts, session, out / "model", a->teacher, a->no_teacher, eo, summary,
                           human_model(p.task, recordings.size(), m));
    };
  });
}

nlohmann::json change_table_json(const ChangeTable& t) {
  return {{"pre", t.pre},
          {"post", t.post},
          {"followed", t.followed},
          {"propagated", t.propagated},
          {"propagated_post", t.propagated_post},
          {"retries", t.retries},
          {"pre_total", t.pre_total},
          {"post_total", t.post_total},
          {"followed_total", t.followed_total},
          {"propagated_total", t.propagated_total},
          {"retries_total", t.retries_total},
          {"total", t.total()}};
}

}  // namespace ilbert::cli
