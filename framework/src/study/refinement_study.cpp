// The refinement study of §4.3 (Table 4) on simulated users.
#include "ilbert/files.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/study.hpp"

namespace ilbert {

namespace {

void add_table(ChangeTable& sum, const ChangeTable& t) {
  for (const auto& [action, features] : t.pre)
    for (const auto& [feature, n] : features) sum.pre[action][feature] += n;
  for (const auto& [action, features] : t.post)
    for (const auto& [feature, n] : features) sum.post[action][feature] += n;
  for (const auto& [action, features] : t.followed)
    for (const auto& [feature, n] : features) sum.followed[action][feature] += n;
  for (const auto& [action, features] : t.propagated)
    for (const auto& [feature, n] : features) sum.propagated[action][feature] += n;
  for (const auto& [action, features] : t.propagated_post)
    for (const auto& [feature, n] : features) sum.propagated_post[action][feature] += n;
  for (const auto& [action, n] : t.retries) sum.retries[action] += n;
  sum.pre_total += t.pre_total;
  sum.post_total += t.post_total;
  sum.followed_total += t.followed_total;
  sum.propagated_total += t.propagated_total;
  sum.retries_total += t.retries_total;
}

}  // namespace

StudyRun refined_run(Session& session, const std::filesystem::path& model,
                     const std::string& teacher_name, const std::string& scenario,
                     std::uint64_t user, std::uint64_t seed, ChangeTable& sum,
                     RefinementReport* report, const YAML::Node& teacher_params) {
  ModelStore store = ModelStore::open(model, session.pipeline());
  // One user per seed.
  auto teacher = session.make_teacher(teacher_name, scenario, user, teacher_params);
  Refiner refiner(session, store, *teacher);
  ExecuteOptions eo;
  eo.scenario = scenario;
  eo.seed = seed;
  RefinementReport r = refiner.execute(eo);
  add_table(sum, r.table);
  StudyRun run;
  run.seed = seed;
  run.success = r.execution.success;
  run.pre = r.table.pre_total;
  run.post = r.table.post_total;
  run.followed = r.table.followed_total;
  run.propagated = r.table.propagated_total;
  run.retries = r.table.retries_total;
  run.questions = r.questions;
  run.info_requests = r.info_requests;
  run.contradictions = r.contradictions;
  run.undone = r.undone;
  run.failure = r.execution.success ? "" : r.execution.failure;
  if (report) *report = std::move(r);
  return run;
}

int StudyResult::successes(const std::vector<StudyRun>& runs) const {
  int n = 0;
  for (const auto& r : runs) n += r.success;
  return n;
}

namespace {

double mean_of(const std::vector<StudyRun>& runs, int StudyRun::*field) {
  double s = 0;
  for (const auto& r : runs) s += r.*field;
  return runs.empty() ? 0 : s / static_cast<double>(runs.size());
}

}  // namespace

double StudyResult::mean_pre(const std::vector<StudyRun>& runs) const {
  return mean_of(runs, &StudyRun::pre);
}
double StudyResult::mean_post(const std::vector<StudyRun>& runs) const {
  return mean_of(runs, &StudyRun::post);
}
double StudyResult::mean_followed(const std::vector<StudyRun>& runs) const {
  return mean_of(runs, &StudyRun::followed);
}
double StudyResult::mean_propagated(const std::vector<StudyRun>& runs) const {
  return mean_of(runs, &StudyRun::propagated);
}
double StudyResult::mean_retries(const std::vector<StudyRun>& runs) const {
  return mean_of(runs, &StudyRun::retries);
}

StudyResult run_refinement_study(Session& session, const StudyOptions& o) {
  if (o.work_dir.empty()) throw LogicError("run_refinement_study: no work folder");
  StudyResult result;
  result.scenario = o.scenario;
  for (int k = 0; k < o.seeds; ++k) {
    const std::uint64_t seed = o.first_seed + static_cast<std::uint64_t>(k);
    const std::filesystem::path dir = o.work_dir / ("seed_" + std::to_string(seed));
    std::filesystem::remove_all(dir);
    DemoRequest req;
    req.out_dir = dir / "recordings";
    req.participants = 1;  // each seed is one user teaching the robot
    req.demos_per_participant = session.pipeline().demos_per_participant;
    req.seed = seed;
    save_model(session.learn(session.prepare_all(session.make_demos(req))), dir / "model");
    result.first.push_back(refined_run(session, dir / "model", o.teacher, o.scenario, seed, seed,
                                       result.first_table, nullptr, o.teacher_params));
    result.second.push_back(refined_run(session, dir / "model", o.teacher, o.scenario, seed,
                                        seed + o.second_offset, result.second_table, nullptr,
                                        o.teacher_params));
  }
  return result;
}

}  // namespace ilbert
