// A simulated participant's executions in `eval study` (§4.3.3, §4.3.5, §4.3.6).
#include <filesystem>

#include "ilbert/files.hpp"
#include "ilbert/progress.hpp"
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
  r.propagated = run.propagated;
  r.retries = run.retries;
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

namespace {

/// `p` with stage `role`'s params replaced by `params`. The stage is made
/// anew: assigning a YAML::Node over a copied one writes into the node the
/// copies share, the task's own pipeline included.
Pipeline with_stage_params(const Pipeline& p, const std::string& role, const YAML::Node& params) {
  Pipeline out = p;
  const StageSpec* stage = p.stage(role);
  if (!stage) return out;
  StageSpec changed{stage->role, stage->plugin, params, stage->where, stage->params_where};
  out.stages.erase(role);
  out.stages.emplace(role, std::move(changed));
  return out;
}

/// `p` with `overrides` merged over stages.demos.params (a demonstrator of
/// its own: the fallback's, an extended group's).
Pipeline with_demo_params(const Pipeline& p, const YAML::Node& overrides) {
  const StageSpec* demos = p.stage("demos");
  if (!demos) return p;
  const YAML::Node own =
      demos->params && demos->params.IsMap() ? demos->params : YAML::Node(YAML::NodeType::Map);
  return with_stage_params(p, "demos", merge_yaml(YAML::Clone(own), overrides));
}

std::string first_line(const std::string& s) {
  const std::string line = s.substr(0, s.find('\n'));
  return line.size() > 160 ? line.substr(0, 157) + "..." : line;
}

}  // namespace

Pipeline study_run_pipeline(const Pipeline& p, const StudySpec& spec) {
  const StageSpec* backend = p.stage("backend");
  if (!backend || spec.robot_observation_noise < 0) return p;
  YAML::Node params =
      backend->params && backend->params.IsMap() ? YAML::Clone(backend->params) : YAML::Node();
  params["observation_noise"] = spec.robot_observation_noise;
  return with_stage_params(p, "backend", params);
}

Pipeline fallback_pipeline(const Pipeline& p, const StudySpec& spec) {
  return with_demo_params(p, spec.fallback_demo_params);
}

Pipeline extended_pipeline(const Pipeline& p, const ExtendedGroup& group) {
  return with_demo_params(p, group.demo_params);
}

BuiltTree build_tree(Session& session, const std::vector<Demonstration>& demos,
                     const std::vector<std::string>& task_actions,
                     const std::set<std::string>& demonstrated) {
  BuiltTree out;
  try {
    LearnedModel m = session.learn(demos);
    std::set<std::string> in_tree;
    for (const auto& n : m.tree.nodes)
      if (n.kind == NodeKind::Action) in_tree.insert(n.action_name);
    std::string missing_shown, missing_task;
    for (const auto& a : demonstrated)
      if (!in_tree.count(a) && missing_shown.empty()) missing_shown = a;
    for (const auto& a : task_actions)
      if (!in_tree.count(a) && missing_task.empty()) missing_task = a;
    out.lenient = missing_shown.empty();
    if (!out.lenient) {
      out.reason = "the tree has no " + missing_shown;
    } else if (!missing_task.empty()) {
      out.reason = "the tree has no " + missing_task + " (not demonstrated)";
    } else {
      out.model = std::move(m);
    }
  } catch (const std::exception& e) {  // PlanningError, an InputError of the learner
    out.reason = first_line(e.what());
  }
  return out;
}

BuiltTree fallback_tree(const Pipeline& pipeline, const PluginRegistry& registry,
                        const StudySpec& spec, const fs::path& dir, std::uint64_t user) {
  NoProgress quiet;
  Session session(fallback_pipeline(pipeline, spec), registry, quiet);
  DemoRequest req;
  req.out_dir = dir;
  fs::remove_all(req.out_dir);
  req.participants = 1;
  req.demos_per_participant = spec.demos_per_participant;
  req.seed = user;
  req.profile = spec.fallback_profile;
  return build_tree(session, session.prepare_all(session.make_demos(req)), spec.actions, {});
}

std::optional<LearnedModel> tree_to_run(BuiltTree own, const std::function<BuiltTree()>& fallback,
                                        std::string& model_used) {
  if (own.model) {
    model_used = "classifier";
    return std::move(own.model);
  }
  BuiltTree other = fallback();
  model_used = other.model ? "fallback" : "none";
  return std::move(other.model);
}

void run_participant(Session& session, const StudySpec& spec, const LearnedModel& model,
                     const fs::path& dir, std::uint64_t user, ParticipantResult& out) {
  const fs::path folder = dir / "model";
  fs::remove_all(folder);
  save_model(model, folder);
  out.first = refined(session, spec, folder, spec.scenario, user, user);
  out.second = refined(session, spec, folder, spec.scenario, user, user + kSecondOffset);
  if (!spec.reactivity_scenario.empty()) {
    // Figure 10: the refined tree reacts by itself, no teacher. The paper
    // disturbs a tree that is carrying, so each trial starts where the
    // refined tree does the task undisturbed (a start outside what it
    // handles measures the start, not the reaction).
    const LearnedModel refined_model = ModelStore::open(folder, session.pipeline()).model();
    for (int k = 0; k < spec.reactivity_trials; ++k) {
      ReactivityTrial trial;
      for (int j = 0; j < kReactivityDraws && !trial.handled; ++j) {
        ExecuteOptions plain;
        plain.scenario = spec.scenario;
        plain.seed =
            user + kReactivityOffset + static_cast<std::uint64_t>(k * kReactivityDraws + j);
        ++trial.draws;
        trial.start_seed = plain.seed;
        trial.handled = session.execute(refined_model, plain).success;
      }
      if (trial.handled) {
        ExecuteOptions eo;
        eo.scenario = spec.reactivity_scenario;
        eo.seed = trial.start_seed;
        const ExecutionReport disturbed = session.execute(refined_model, eo);
        trial.reached = !disturbed.disturbances.empty();
        trial.done = disturbed.success;
      }
      out.reactivity.push_back(trial);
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
