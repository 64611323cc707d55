// Shared pieces of the `ilbert` commands: output mode, progress bar, exit codes.
// Nothing below the CLI includes this file.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "ilbert/folder_lock.hpp"
#include "ilbert/plugin_registry.hpp"
#include "ilbert/progress.hpp"

namespace ilbert::cli {

enum ExitCode { kOk = 0, kTaskFailed = 1, kBadInput = 2, kEnvironment = 3 };

/// The exit codes as the help text and the docs list them.
inline constexpr const char* kExitCodesHelp =
    "Exit codes: 0 ok, 1 the task or run failed, 2 bad input (a file or argument is wrong), "
    "3 the environment failed (disk full, permission denied, I/O error; see "
    "docs/reliability.md).";

struct Options {
  bool json = false;
  bool quiet = false;
};

/// A progress bar on stderr when it is a terminal; silent when piped or --json.
class TerminalProgress final : public Progress {
 public:
  explicit TerminalProgress(const Options& o);
  ~TerminalProgress() override;
  void update(std::string_view what, long done, long total) override;

 private:
  bool enabled_;
  bool drawn_ = false;
};

/// --seed values: a decimal integer from 0 to 2^63 - 1 (a sign, a fraction or
/// more digits is an error, not a wrap-around to the same seed).
inline constexpr const char* kSeedRange = "0 to 9223372036854775807";
const CLI::Validator& seed_range();
/// Counts (--participants, --seeds): a decimal integer from 1 to 2^31 - 1.
const CLI::Validator& positive_count();

/// The model folder's lock (flock on DIR/.lock): ilbert/folder_lock.hpp.
using ilbert::FolderLock;

/// Loads plugins and reports load errors on stderr (one line each).
std::unique_ptr<PluginRegistry> load_registry(const Options& o, bool report_errors = true);

/// `--motions`: "" keeps the pipeline's `motion:`s; "primitive" drops them;
/// "learned" or a motion_learner's name gives every action whose motion can
/// be learned one (use_learned_motions). Throws InputError (exit 2) for an
/// unknown plugin or a pipeline where no action can.
void apply_motions_option(Pipeline& pipeline, const std::string& motions,
                          const PluginRegistry& registry);

/// The `eval` parent command (created on first use; evaluations of several
/// files hang under it).
CLI::App* eval_command(CLI::App& app);

/// What a command writes into its --out folder.
enum class OutKind {
  Model,       // learn: conditions.yaml, bt.xml, bt.dot, bt.svg, history.jsonl, extra_demos/
  Recordings,  // demos: one folder per recording (meta.yaml inside)
  Run,         // run: recordings/ and model/ of those kinds
};

/// Makes `dir` ready for `command` ("learn", ...) to write into. Missing or
/// empty: nothing to do. Otherwise an InputError (exit 2) unless `force`;
/// with `force` everything in it must be what `command` writes (else an
/// InputError naming the first other entry, and nothing is removed), and
/// all of it is removed, so no old history or recording outlives the command.
void prepare_out_dir(const std::filesystem::path& dir, OutKind kind, bool force,
                     const std::string& command);

/// The checks of prepare_out_dir without the removal: whether `dir` holds an
/// earlier output that `force` allows replacing. `learn` replaces it in one
/// step later (replace_folder), so a refused or killed learn keeps it.
bool check_out_dir(const std::filesystem::path& dir, OutKind kind, bool force,
                   const std::string& command);

/// Prints the --json summary (one object on stdout) or the human text.
void emit(const Options& o, const nlohmann::json& summary, const std::string& human);

}  // namespace ilbert::cli
