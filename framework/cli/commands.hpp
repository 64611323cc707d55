#pragma once

#include <CLI/CLI.hpp>
#include <functional>

#include "cli.hpp"
#include "ilbert/refinement.hpp"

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
void register_eval_study(CLI::App& app, Options& opts, std::function<int()>& run);
void register_eval_results(CLI::App& app, Options& opts, std::function<int()>& run);
void register_record(CLI::App& app, Options& opts, std::function<int()>& run);
void register_serve_backend(CLI::App& app, Options& opts, std::function<int()>& run);
void register_serve(CLI::App& app, Options& opts, std::function<int()>& run);

/// Table 4 of the paper as JSON: changes per action and feature, with totals.
nlohmann::json change_table_json(const ChangeTable& t);

}  // namespace ilbert::cli
