// What the pipeline commands print: the --json summary's fields and the
// text of a learned model, an execution and a refinement report.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/session.hpp"

namespace ilbert::cli {

/// The learned model: actions, tree size, rehearsal and dry run.
nlohmann::json model_summary(const LearnedModel& m);
/// "TASK: N demonstrations -> K actions (...), tree of M nodes", the
/// rehearsal's adaptations if any.
std::string human_model(const std::string& task, size_t recordings, const LearnedModel& m);
nlohmann::json execution_summary(const ExecutionReport& r);
/// The verdict, the ticks and the actions started (repeats folded).
std::string human_execution(const ExecutionReport& r);
/// human_execution, then the questions, the changes and every record.
std::string human_refinement(const RefinementReport& r);

/// Executes the model folder with the teacher if there is one (`teacher_name`
/// or stages.teacher) and without help otherwise; prints `summary` with the
/// run's fields added, the text after `human_prefix`. Returns the exit code.
int execute_model(const Options& opts, Session& session, const std::filesystem::path& model_dir,
                  const std::string& teacher_name, bool no_teacher, const ExecuteOptions& eo,
                  nlohmann::json summary, const std::string& human_prefix);

}  // namespace ilbert::cli
