#pragma once

#include <CLI/CLI.hpp>
#include <functional>

#include "cli.hpp"

namespace ilbert::cli {

/// Adds every subcommand to `app`; the parsed one sets `run`.
void register_commands(CLI::App& app, Options& opts, std::function<int()>& run);

void register_validate(CLI::App& app, Options& opts, std::function<int()>& run);
void register_plugins(CLI::App& app, Options& opts, std::function<int()>& run);
void register_demos(CLI::App& app, Options& opts, std::function<int()>& run);
void register_learn(CLI::App& app, Options& opts, std::function<int()>& run);
void register_execute(CLI::App& app, Options& opts, std::function<int()>& run);
void register_run(CLI::App& app, Options& opts, std::function<int()>& run);
void register_extract(CLI::App& app, Options& opts, std::function<int()>& run);
void register_segmentation(CLI::App& app, Options& opts, std::function<int()>& run);
void register_eval_refinement(CLI::App& app, Options& opts, std::function<int()>& run);

}  // namespace ilbert::cli
