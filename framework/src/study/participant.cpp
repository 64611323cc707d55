// A simulated participant's executions in `eval study` (§4.3.3, §4.3.5, §4.3.6).
#include <filesystem>

#include "ilbert/files.hpp"
#include "ilbert/study.hpp"

namespace ilbert {

namespace fs = std::filesystem;

namespace {

// Start states of a participant's runs: the first from the user's seed, the
// others offset from it (the refinement study's second run is seed + 100).
constexpr std::uint64_t kSecondOffset = 100, kReactivityOffset = 200, kExtensionOffset = 300;

StudyRunResult run_result(const StudyRun& run, const RefinementReport& report) {
  StudyRunResult r;
  r.ran = true;
  r.success = run.success;
  r.start_seed = run.seed;
  r.pre = run.pre;
  r.post = run.post;
  r.followed = run.followed;
  r.questions = run.questions;
  r.failure = run.failure;
  r.undone = run.undone;
  r.contradictions = run.contradictions;
  r.info_requests = run.info_requests;
  r.table = report.table;
  for (const auto& rec : report.records) r.grown += rec.resolution == "grow";
  return r;
}

StudyRunResult refined(Session& session, const StudySpec& spec, const fs::path& model,
                       const std::string& scenario, std::uint64_t user, std::uint64_t seed) {
  ChangeTable sum;
  RefinementReport report;
  const StudyRun run = refined_run(session, model, spec.teacher, scenario, user, seed, sum, &report,
                                   spec.teacher_params);
  return run_result(run, report);
}

}  // namespace

void run_participant(Session& session, const StudySpec& spec, const LearnedModel& model,
                     const fs::path& dir, std::uint64_t user, ParticipantResult& out) {
  const fs::path folder = dir / "model";
  fs::remove_all(folder);
  save_model(model, folder);
  out.first = refined(session, spec, folder, spec.scenario, user, user);
  out.second = refined(session, spec, folder, spec.scenario, user, user + kSecondOffset);
  if (!spec.reactivity_scenario.empty()) {
    // Figure 10: the refined tree reacts by itself; no teacher.
    const LearnedModel refined_model = ModelStore::open(folder, session.pipeline()).model();
    for (int k = 0; k < spec.reactivity_trials; ++k) {
      ExecuteOptions eo;
      eo.scenario = spec.reactivity_scenario;
      eo.seed = user + kReactivityOffset + static_cast<std::uint64_t>(k);
      out.reactivity.push_back(session.execute(refined_model, eo).success);
    }
  }
  if (!spec.extension_scenario.empty()) {
    // Figure 11 on a copy: the extension must not change what the other
    // figures measured.
    const fs::path copy = dir / "extension_model";
    fs::remove_all(copy);
    fs::copy(folder, copy, fs::copy_options::recursive);
    out.extension =
        refined(session, spec, copy, spec.extension_scenario, user, user + kExtensionOffset);
  }
}

}  // namespace ilbert
