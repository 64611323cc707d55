// ilbert learn | execute | run
#include <sstream>

#include "commands.hpp"
#include "ilbert/session.hpp"

namespace ilbert::cli {

namespace fs = std::filesystem;

namespace {

nlohmann::json model_summary(const LearnedModel& m) {
  nlohmann::json actions = nlohmann::json::array();
  for (const auto& a : m.model.actions) actions.push_back(a.name);
  return {{"actions", actions},
          {"tree_nodes", m.tree.compacted().size()},
          {"demonstrations", m.model.starts.size()}};
}

nlohmann::json execution_summary(const ExecutionReport& r) {
  return {{"success", r.success}, {"tree_status", status_name(r.status)}, {"ticks", r.ticks},
          {"seconds", r.seconds}, {"actions_started", r.actions_started}, {"halted", r.halted},
          {"failure", r.failure}};
}

std::string human_execution(const ExecutionReport& r) {
  std::ostringstream s;
  s << (r.success ? "task done" : "task NOT done") << " after " << r.ticks << " ticks ("
    << r.seconds << " s simulated); actions:";
  for (const auto& a : r.actions_started) s << " " << a;
  if (!r.halted.empty()) {
    s << "; halted:";
    for (const auto& a : r.halted) s << " " << a;
  }
  if (!r.failure.empty()) s << "\n  why: " << r.failure;
  return s.str();
}

}  // namespace

void register_learn(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand("learn", "Learn conditions and a Behavior Tree from recordings");
  struct Args {
    std::string pipeline, demos, out;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file")->required();
  cmd->add_option("--demos", a->demos, "Folder of recordings")->required();
  cmd->add_option("--out", a->out, "Model folder to write")->required();
  cmd->callback([&opts, &run, a] {
    run = [&opts, a] {
      auto registry = load_registry(opts);
      TerminalProgress progress(opts);
      Session session(load_pipeline(a->pipeline, registry.get()), *registry, progress);
      auto demos = session.prepare_all(find_recordings(a->demos));
      LearnedModel m = session.learn(demos);
      save_model(m, a->out);
      nlohmann::json j = model_summary(m);
      j["ok"] = true;
      j["model"] = a->out;
      emit(opts, j,
           "learned " + std::to_string(m.model.actions.size()) + " actions, tree of " +
               std::to_string(m.tree.compacted().size()) + " nodes -> " + a->out);
      return kOk;
    };
  });
}

void register_execute(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand("execute", "Run a learned model's tree on the pipeline's backend");
  struct Args {
    std::string pipeline, model, scenario, teacher;
    std::uint64_t seed = 1;
    bool list = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file")->required();
  cmd->add_option("--model", a->model, "Model folder (from learn or run)");
  cmd->add_option("--scenario", a->scenario, "A scenario declared in the pipeline");
  cmd->add_option("--seed", a->seed, "Seed of the start state");
  cmd->add_flag("--list-scenarios", a->list, "List the pipeline's scenarios and exit");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a] {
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
      TerminalProgress progress(opts);
      Session session(p, *registry, progress);
      LearnedModel m = load_model(a->model, session.pipeline());
      ExecuteOptions eo;
      eo.scenario = a->scenario;
      eo.seed = a->seed;
      ExecutionReport r = session.execute(m, eo);
      nlohmann::json j = execution_summary(r);
      j["ok"] = r.success;
      j["model"] = a->model;
      emit(opts, j, human_execution(r));
      return r.success ? kOk : kTaskFailed;
    };
  });
}

void register_run(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd =
      app.add_subcommand("run", "The whole pipeline: demonstrations -> learning -> execution");
  struct Args {
    std::string pipeline, out, scenario, profile;
    std::uint64_t seed = 1;
    int participants = 1;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file")->required();
  cmd->add_option("--out", a->out,
                  "Output folder (recordings/ and model/ inside); default out/TASK");
  cmd->add_option("--scenario", a->scenario, "Execute in this scenario");
  cmd->add_option("--seed", a->seed, "Seed of the demonstrations and of the start state");
  cmd->add_option("--profile", a->profile, "Participant profile of the demo source");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a] {
      auto registry = load_registry(opts);
      TerminalProgress progress(opts);
      Session session(load_pipeline(a->pipeline, registry.get()), *registry, progress);
      const Pipeline& p = session.pipeline();
      const fs::path out = a->out.empty() ? fs::path("out") / p.task : fs::path(a->out);
      DemoRequest req;
      req.out_dir = out / "recordings";
      req.participants = a->participants;
      req.demos_per_participant = p.demos_per_participant;
      req.seed = a->seed;
      req.profile = a->profile;
      auto recordings = session.make_demos(req);
      auto demos = session.prepare_all(recordings);
      LearnedModel m = session.learn(demos);
      save_model(m, out / "model");
      ExecuteOptions eo;
      eo.scenario = a->scenario;
      eo.seed = a->seed;
      ExecutionReport r = session.execute(m, eo);
      nlohmann::json j = model_summary(m);
      j["execution"] = execution_summary(r);
      j["ok"] = r.success;
      j["recordings"] = (out / "recordings").string();
      j["model"] = (out / "model").string();
      std::ostringstream h;
      h << p.task << ": " << recordings.size() << " demonstrations -> " << m.model.actions.size()
        << " actions (";
      for (size_t i = 0; i < m.model.actions.size(); ++i)
        h << (i ? ", " : "") << m.model.actions[i].name;
      h << "), tree of " << m.tree.compacted().size() << " nodes\n"
        << human_execution(r) << "\nmodel: " << (out / "model").string();
      emit(opts, j, h.str());
      return r.success ? kOk : kTaskFailed;
    };
  });
}

}  // namespace ilbert::cli
