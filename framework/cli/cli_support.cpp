#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "cli.hpp"
#include "ilbert/error.hpp"

namespace ilbert::cli {

TerminalProgress::TerminalProgress(const Options& o)
    : enabled_(!o.json && !o.quiet && ::isatty(STDERR_FILENO)) {}

TerminalProgress::~TerminalProgress() {
  if (drawn_) std::fputs("\n", stderr);
}

void TerminalProgress::update(std::string_view what, long done, long total) {
  if (!enabled_ || total <= 0) return;
  const int width = 30;
  const int filled = static_cast<int>(width * std::min(done, total) / total);
  std::string bar(filled, '#');
  bar.resize(width, '.');
  std::fprintf(stderr, "\r  [%s] %ld/%ld %.*s   ", bar.c_str(), done, total,
               static_cast<int>(what.size()), what.data());
  std::fflush(stderr);
  drawn_ = true;
  if (done >= total) {
    std::fputs("\n", stderr);
    drawn_ = false;
  }
}

const CLI::Validator& seed_range() {
  static const CLI::Validator v(
      [](const std::string& s) -> std::string {
        const std::string why = std::string("a seed is an integer from ") + kSeedRange;
        if (s.empty() || s.size() > 19 || s.find_first_not_of("0123456789") != std::string::npos)
          return why + ", got '" + s + "'";
        if (s.size() == 19 && s > "9223372036854775807") return why + ", got '" + s + "'";
        return {};
      },
      std::string("SEED in ") + kSeedRange);
  return v;
}

const CLI::Validator& positive_count() {
  // CLI::PositiveNumber would print its bound, DBL_MAX, in 309 digits.
  static const CLI::Validator v(
      [](const std::string& s) -> std::string {
        const std::string why = "a count is a whole number from 1 to 2147483647";
        if (s.empty() || s.size() > 10 || s.find_first_not_of("0123456789") != std::string::npos ||
            std::stoll(s) < 1 || std::stoll(s) > 2147483647LL)
          return why + ", got '" + s + "'";
        return {};
      },
      "COUNT from 1 to 2147483647");
  return v;
}

std::unique_ptr<PluginRegistry> load_registry(const Options& o, bool report_errors) {
  auto reg = PluginRegistry::discover();
  if (report_errors && !o.quiet)
    for (const auto& e : reg->errors()) std::cerr << "warning: plugin " << e.str() << "\n";
  return reg;
}

void emit(const Options& o, const nlohmann::json& summary, const std::string& human) {
  if (o.json)
    std::cout << summary.dump() << std::endl;
  else if (!human.empty())
    std::cout << human << (human.back() == '\n' ? "" : "\n");
}

CLI::App* eval_command(CLI::App& app) {
  auto found = app.get_subcommands([](CLI::App* s) { return s->get_name() == "eval"; });
  if (!found.empty()) return found.front();
  auto* eval = app.add_subcommand("eval", "Reproduce the paper's evaluations");
  eval->require_subcommand(1);
  return eval;
}

}  // namespace ilbert::cli

namespace ilbert::cli {

void apply_motions_option(Pipeline& pipeline, const std::string& motions,
                          const PluginRegistry& registry) {
  if (motions.empty()) return;
  const SourceLocation at{pipeline.file.string()};
  if (motions == "primitive") {
    for (auto& a : pipeline.actions) a.motion.clear(), a.motion_frame.clear();
    return;
  }
  const std::string plugin =
      motions == "learned"
          ? (pipeline.stage("motion") ? pipeline.stage("motion")->plugin : kDefaultMotionLearner)
          : motions;
  const PluginInfo* info = registry.find(plugin);
  if (!info || info->kind != PluginKind::MotionLearner)
    throw InputError(at, "--motions " + motions + ": no motion_learner plugin '" + plugin +
                             "' (known: " + registry.names_of(PluginKind::MotionLearner) + ")");
  if (use_learned_motions(pipeline, plugin) == 0)
    throw InputError(at, "--motions " + motions +
                             ": no action's motion can be learned (entities.hand declared, a "
                             "target among the pipeline's entities)");
}

}  // namespace ilbert::cli
