// ilbert eval merge | eval tasks: the outputs of `eval study` runs read back,
// merged into one study's or summed up one row per task.
#include "commands.hpp"
#include "ilbert/files.hpp"
#include "ilbert/study.hpp"

namespace ilbert::cli {

namespace fs = std::filesystem;

namespace {

void register_merge(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = eval_command(app)->add_subcommand(
      "merge", "Merge the outputs of `eval study --shard` runs into those of one full run");
  struct Args {
    std::vector<std::string> dirs;
    std::string out;
    bool force = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DIR", a->dirs, "Output folders of the shards")->required();
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_flag("--force", a->force, "Replace an earlier merge's outputs in --out");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a]() -> int {
      std::vector<StudyResults> parts;
      std::vector<std::string> files;
      for (const auto& d : a->dirs) {
        files.push_back((fs::path(d) / "results.json").string());
        parts.push_back(read_study_results(d));
      }
      const StudyResults merged = merge_study_results(std::move(parts), files);
      prepare_study_out(a->out, a->force);
      write_study_outputs(merged, a->out);
      emit(opts, {{"ok", true}, {"out", a->out}, {"participants", merged.rows.size()}},
           "eval merge: " + std::to_string(merged.rows.size()) + " participants -> " +
               (fs::path(a->out) / "results.md").string() + "\n");
      return kOk;
    };
  });
}

void register_tasks(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = eval_command(app)->add_subcommand(
      "tasks", "One summary row per `eval study` output (a task each): docs/results.md's table");
  struct Args {
    std::vector<std::string> dirs;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DIR", a->dirs, "Output folders of `eval study` runs, in the table's order")
      ->required();
  cmd->add_option("--out", a->out, "Markdown file to write")->required();
  cmd->callback([&opts, &run, a] {
    run = [&opts, a]() -> int {
      std::vector<StudyResults> runs;
      for (const auto& d : a->dirs) runs.push_back(read_study_results(d));
      write_file_atomic(a->out, study_tasks_markdown(runs));
      emit(opts, {{"ok", true}, {"out", a->out}, {"studies", runs.size()}},
           "eval tasks: " + std::to_string(runs.size()) + " studies -> " + a->out + "\n");
      return kOk;
    };
  });
}

}  // namespace

void register_eval_results(CLI::App& app, Options& opts, std::function<int()>& run) {
  register_merge(app, opts, run);
  register_tasks(app, opts, run);
}

}  // namespace ilbert::cli
