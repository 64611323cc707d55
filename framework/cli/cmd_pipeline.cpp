// ilbert learn | execute | run (what they print: summaries.hpp)
#include "commands.hpp"
#include "ilbert/files.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/session.hpp"
#include "summaries.hpp"

namespace ilbert::cli {

namespace fs = std::filesystem;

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
      const LearnedModel m = learn_or_keep_conditions(
          session, session.prepare_all(recordings), a->out, [&](const LearnedModel& c) {
            replace_folder(a->out, lock, [&](const fs::path& s) { save_conditions(c, s); });
          });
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
      const LearnedModel m = learn_or_keep_conditions(
          session, session.prepare_all(recordings), out / "model",
          [&](const LearnedModel& c) { save_conditions(c, out / "model"); });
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

}  // namespace ilbert::cli
