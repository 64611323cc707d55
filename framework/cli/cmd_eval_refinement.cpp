// ilbert eval refinement: the paper's Table 4 study on simulated users
// (run_refinement_study; its report: ilbert/study.hpp).
#include "commands.hpp"
#include "ilbert/files.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/study.hpp"

namespace ilbert::cli {

namespace fs = std::filesystem;

namespace {

nlohmann::json runs_json(const std::vector<StudyRun>& runs) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : runs)
    a.push_back({{"seed", r.seed},
                 {"success", r.success},
                 {"pre", r.pre},
                 {"post", r.post},
                 {"followed", r.followed},
                 {"propagated", r.propagated},
                 {"retries", r.retries},
                 {"questions", r.questions},
                 {"info_requests", r.info_requests},
                 {"contradictions", r.contradictions},
                 {"undone", r.undone},
                 {"failure", r.failure}});
  return a;
}

}  // namespace

void register_eval_refinement(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = eval_command(app)->add_subcommand(
      "refinement",
      "Refinement study (paper §4.3, Table 4): per seed learn, refine a first run in the "
      "scenario, run the refined model again from a new start; changes per run");
  struct Args {
    std::string pipeline, work, teacher;
    std::vector<std::string> scenarios;
    int seeds = 20;
    std::uint64_t first_seed = 1;
    bool study_users = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file (with a teacher stage)")->required();
  cmd->add_option("--scenario", a->scenarios,
                  "Scenario to study (repeatable; default: every scenario of the pipeline)");
  cmd->add_option("--seeds", a->seeds, "Seeds (simulated users) per scenario")
      ->check(positive_count());
  cmd->add_option("--first-seed", a->first_seed, "First seed; the second run uses seed + 100")
      ->check(seed_range());
  cmd->add_option("--teacher", a->teacher, "Teacher plugin (default: stages.teacher)");
  cmd->add_option("--work", a->work,
                  "Folder for each seed's recordings and model (default: out/TASK_refinement)");
  cmd->add_flag("--study-users", a->study_users,
                "Users who can be wrong: the error model of the pipeline's study block "
                "(study.teacher_params, each seed drawing its rates) over the teacher's params");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a]() -> int {
      auto registry = load_registry(opts);
      TerminalProgress progress(opts);
      Session session(load_pipeline(a->pipeline, registry.get()), *registry, progress);
      const Pipeline& p = session.pipeline();
      if (a->teacher.empty() && !p.stage("teacher"))
        throw InputError(p.file.string() + ": eval refinement needs stages.teacher or --teacher");
      const std::vector<std::string> scenarios = refinement_scenarios(p, a->scenarios);
      const fs::path work =
          a->work.empty() ? fs::path("out") / (p.task + "_refinement") : fs::path(a->work);
      confine_writes({work});
      const YAML::Node error_model =
          a->study_users ? study_users_error_model(p, *registry) : YAML::Node();
      nlohmann::json j{{"ok", true}, {"seeds", a->seeds}, {"scenarios", nlohmann::json::array()}};
      std::vector<StudyResult> results;
      bool all_done = true;
      for (std::size_t k = 0; k < scenarios.size(); ++k) {
        progress.update("refinement study", static_cast<long>(k),
                        static_cast<long>(scenarios.size()));
        StudyOptions so;
        so.scenario = scenarios[k];
        so.seeds = a->seeds;
        so.first_seed = a->first_seed;
        so.teacher = a->teacher;
        so.teacher_params = error_model;
        so.work_dir = work / scenarios[k];
        const StudyResult r = run_refinement_study(session, so);
        all_done =
            all_done && r.successes(r.first) == a->seeds && r.successes(r.second) == a->seeds;
        j["scenarios"].push_back({{"scenario", r.scenario},
                                  {"first",
                                   {{"success", r.successes(r.first)},
                                    {"mean_pre", r.mean_pre(r.first)},
                                    {"mean_post", r.mean_post(r.first)},
                                    {"mean_followed", r.mean_followed(r.first)},
                                    {"mean_propagated", r.mean_propagated(r.first)},
                                    {"mean_retries", r.mean_retries(r.first)},
                                    {"changes", change_table_json(r.first_table)},
                                    {"runs", runs_json(r.first)}}},
                                  {"second",
                                   {{"success", r.successes(r.second)},
                                    {"mean_pre", r.mean_pre(r.second)},
                                    {"mean_post", r.mean_post(r.second)},
                                    {"mean_followed", r.mean_followed(r.second)},
                                    {"mean_propagated", r.mean_propagated(r.second)},
                                    {"mean_retries", r.mean_retries(r.second)},
                                    {"changes", change_table_json(r.second_table)},
                                    {"runs", runs_json(r.second)}}}});
        results.push_back(r);
      }
      progress.update("refinement study", static_cast<long>(scenarios.size()),
                      static_cast<long>(scenarios.size()));
      j["ok"] = all_done;
      emit(opts, j, refinement_study_markdown(results));
      return all_done ? kOk : kTaskFailed;
    };
  });
}

}  // namespace ilbert::cli
