// ilbert eval refinement: the paper's Table 4 study on simulated users.
#include <iomanip>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "ilbert/files.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/schema.hpp"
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

std::string row(const StudyResult& r) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2) << "| " << r.scenario;
  for (const auto* runs : {&r.first, &r.second})
    s << " | " << r.successes(*runs) << "/" << runs->size() << " | " << r.mean_pre(*runs) << " | "
      << r.mean_post(*runs) << " | " << r.mean_followed(*runs) << " | " << r.mean_propagated(*runs)
      << " | " << r.mean_retries(*runs);
  s << " |\n";
  return s.str();
}

/// What the users' slips cost in one scenario, both runs.
std::string slips(const StudyResult& r) {
  int questions = 0, info = 0, contradictions = 0, undone = 0;
  for (const auto* runs : {&r.first, &r.second})
    for (const auto& run : *runs) {
      questions += run.questions;
      info += run.info_requests;
      contradictions += run.contradictions;
      undone += run.undone;
    }
  std::ostringstream s;
  s << r.scenario << ": " << questions << " questions, " << info << " info requests, "
    << contradictions << " contradictions asked about, " << undone << " answers undone\n";
  return s.str();
}

/// Table 4's layout: changes per action and feature, first / second run;
/// asked-for, followed and propagated changes in their own columns, all in
/// the totals, and the retries per action.
std::string table4(const StudyResult& r) {
  std::ostringstream s;
  s << "\n"
    << r.scenario << ": changes summed over " << r.first.size() << " seeds\n\n"
    << "| condition | action | feature | first run: asked | followed | propagated | second run: "
       "asked | followed | propagated |\n|---|---|---|---|---|---|---|---|---|\n";
  using Cells = ChangeTable::Cells;
  auto cell = [](const Cells& c, const std::string& action, const std::string& f) {
    auto a = c.find(action);
    if (a == c.end()) return 0;
    auto n = a->second.find(f);
    return n == a->second.end() ? 0 : n->second;
  };
  static const Cells kNone;
  for (const char* side : {"pre", "post"}) {
    const bool pre = std::string(side) == "pre";
    // Per run: asked, followed (pre-conditions only), propagated.
    std::vector<const Cells*> cols;
    for (const ChangeTable* t : {&r.first_table, &r.second_table}) {
      cols.push_back(pre ? &t->pre : &t->post);
      cols.push_back(pre ? &t->followed : &kNone);
      cols.push_back(pre ? &t->propagated : &t->propagated_post);
    }
    std::map<std::string, std::set<std::string>> rows;
    for (const Cells* c : cols)
      for (const auto& [action, features] : *c)
        for (const auto& [f, n] : features) rows[action].insert(f);
    for (const auto& [action, features] : rows)
      for (const auto& f : features) {
        s << "| " << side << " | " << action << " | " << f;
        for (const Cells* c : cols) s << " | " << cell(*c, action, f);
        s << " |\n";
      }
  }
  std::set<std::string> retried;
  for (const ChangeTable* t : {&r.first_table, &r.second_table})
    for (const auto& [action, n] : t->retries) retried.insert(action);
  for (const auto& action : retried) {
    auto n = [&](const ChangeTable& t) {
      auto it = t.retries.find(action);
      return it == t.retries.end() ? 0 : it->second;
    };
    s << "| retry | " << action << " | | " << n(r.first_table) << " | | | " << n(r.second_table)
      << " | | |\n";
  }
  auto totals = [&](const char* what, int ChangeTable::*field) {
    s << "| all | | " << what << " | " << r.first_table.*field << " | | | " << r.second_table.*field
      << " | | |\n";
  };
  totals("pre total (asked + followed + propagated)", &ChangeTable::pre_total);
  totals("post total (asked + propagated)", &ChangeTable::post_total);
  totals("of which followed", &ChangeTable::followed_total);
  totals("of which propagated", &ChangeTable::propagated_total);
  totals("retries", &ChangeTable::retries_total);
  s << "| all | | every change (pre + post + retries) | " << r.first_table.total() << " | | | "
    << r.second_table.total() << " | | |\n";
  return s.str();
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
      std::vector<std::string> scenarios = a->scenarios;
      if (scenarios.empty())
        for (const auto& s : p.scenarios) scenarios.push_back(s.name);
      for (const auto& s : scenarios)
        if (!p.scenario(s))
          throw InputError(p.file.string() + ": --scenario '" + s +
                           "' is not a scenario of the pipeline (ilbert execute " +
                           p.file.string() + " --list-scenarios)");
      const fs::path work =
          a->work.empty() ? fs::path("out") / (p.task + "_refinement") : fs::path(a->work);
      confine_writes({work});
      YAML::Node error_model;
      if (a->study_users) {
        study_spec(p, *registry);  // the block checked, with its place on error
        const YAML::Node study = p.root["study"];
        if (!study["teacher_params"])
          throw InputError(location_of(study, p.file.string()),
                           "--study-users: the study block has no teacher_params");
        error_model = YAML::Clone(study["teacher_params"]);
        error_model.remove("profile");  // extra demonstrations as the teacher's own
      }
      nlohmann::json j{{"ok", true}, {"seeds", a->seeds}, {"scenarios", nlohmann::json::array()}};
      std::string human =
          "| scenario | first: done | pre | post | followed | propagated | retries | second: done "
          "| pre | post | followed | propagated | retries |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
      std::string tables, users = "\nThe users, over both runs of every seed:\n";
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
        human += row(r);
        tables += table4(r);
        users += slips(r);
      }
      progress.update("refinement study", static_cast<long>(scenarios.size()),
                      static_cast<long>(scenarios.size()));
      j["ok"] = all_done;
      emit(opts, j, human + users + tables);
      return all_done ? kOk : kTaskFailed;
    };
  });
}

}  // namespace ilbert::cli
