// What the pipeline commands print (learn, execute, run): a learned model,
// an execution and a refinement report as the --json summary's fields and
// as text, and the execution that execute and run print (summaries.hpp).
#include "summaries.hpp"

#include "commands.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ilbert::cli {

namespace fs = std::filesystem;

nlohmann::json model_summary(const LearnedModel& m) {
  nlohmann::json actions = nlohmann::json::array();
  for (const auto& a : m.model.actions) actions.push_back(a.name);
  nlohmann::json adapted = nlohmann::json::array();
  for (const auto& c : m.rehearsal.changes)
    adapted.push_back(
        {{"action", c.action},
         {"side", c.side},
         {"feature", c.feature},
         // null: a condition the rehearsal learned (none before)
         {"before", std::isnan(c.before.lo) ? nlohmann::json(nullptr)
                                            : nlohmann::json::array({c.before.lo, c.before.hi})},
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

/// Executes the model folder with the teacher if there is one (--teacher or
/// stages.teacher) and without help otherwise; prints the summary.
int execute_model(const Options& opts, Session& session, const fs::path& model_dir,
                  const std::string& teacher_name, bool no_teacher, const ExecuteOptions& eo,
                  nlohmann::json summary, const std::string& human_prefix) {
  const ModelExecution m = execute_model_folder(session, model_dir, teacher_name, no_teacher, eo);
  const RefinementReport& r = m.refinement;
  summary["execution"] = execution_summary(r.execution);
  if (m.refined) {
    summary["changes"] = change_table_json(r.table);
    summary["questions"] = r.questions;
    summary["followed"] = r.followed;
    summary["refinements"] = r.records.size();
    summary["gave_up"] = r.gave_up;
  }
  summary["ok"] = m.success();
  summary["model"] = model_dir.string();
  summary["revision"] = m.revision;
  emit(opts, summary,
       human_prefix + (m.refined ? human_refinement(r) : human_execution(r.execution)) +
           "\nmodel: " + model_dir.string());
  return m.success() ? kOk : kTaskFailed;
}

}  // namespace ilbert::cli
