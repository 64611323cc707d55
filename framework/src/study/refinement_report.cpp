// `eval refinement`'s report (ilbert/study.hpp): per scenario the runs'
// means, what the users' slips cost and Table 4's changes.
#include <iomanip>
#include <set>
#include <sstream>

#include "ilbert/schema.hpp"
#include "ilbert/study.hpp"

namespace ilbert {

namespace {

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

std::vector<std::string> refinement_scenarios(const Pipeline& p,
                                              const std::vector<std::string>& requested) {
  std::vector<std::string> scenarios = requested;
  if (scenarios.empty())
    for (const auto& s : p.scenarios) scenarios.push_back(s.name);
  for (const auto& s : scenarios)
    if (!p.scenario(s))
      throw InputError(p.file.string() + ": --scenario '" + s +
                       "' is not a scenario of the pipeline (ilbert execute " + p.file.string() +
                       " --list-scenarios)");
  return scenarios;
}

YAML::Node study_users_error_model(const Pipeline& p, const PluginRegistry& registry) {
  study_spec(p, registry);  // the block checked, with its place on error
  const YAML::Node study = p.root["study"];
  if (!study["teacher_params"])
    throw InputError(location_of(study, p.file.string()),
                     "--study-users: the study block has no teacher_params");
  YAML::Node error_model = YAML::Clone(study["teacher_params"]);
  error_model.remove("profile");  // extra demonstrations as the teacher's own
  return error_model;
}

std::string refinement_study_markdown(const std::vector<StudyResult>& results) {
  std::string human =
      "| scenario | first: done | pre | post | followed | propagated | retries | second: done "
      "| pre | post | followed | propagated | retries |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::string tables, users = "\nThe users, over both runs of every seed:\n";
  for (const auto& r : results) {
    human += row(r);
    tables += table4(r);
    users += slips(r);
  }
  return human + users + tables;
}

}  // namespace ilbert
