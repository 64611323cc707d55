// ilbert eval study: the paper's study (§4.3) in simulation, run by the
// study library (ilbert/study.hpp); its outputs read back:
// cmd_eval_results.cpp.
#include <chrono>
#include <sstream>

#include "commands.hpp"
#include "ilbert/files.hpp"
#include "ilbert/study.hpp"

namespace ilbert::cli {

namespace fs = std::filesystem;

namespace {

/// "K/N" with 1 <= K <= N.
std::pair<int, int> parse_shard(const std::string& s) {
  const auto slash = s.find('/');
  int k = 0, n = 0;
  try {
    std::size_t used = 0;
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    k = std::stoi(s.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("trailing");
    n = std::stoi(s.substr(slash + 1), &used);
    if (used != s.size() - slash - 1) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw InputError("--shard '" + s + "': expected K/N, e.g. 1/2");
  }
  if (n < 1 || k < 1 || k > n) throw InputError("--shard '" + s + "': needs 1 <= K <= N");
  return {k, n};
}

struct StudyArgs {
  std::string pipeline, out, shard = "1/1", models, seeds;
  int participants = 20, threads = 0;
  bool extended = false;  // Table 2 on the cohort extended by study.extended
  std::uint64_t seed = 1;
  bool force = false;
};

/// "A..B" with A <= B (at most 100 seeds).
std::pair<std::uint64_t, std::uint64_t> parse_seeds(const std::string& s) {
  const auto dots = s.find("..");
  try {
    if (dots == std::string::npos) throw std::invalid_argument("no ..");
    std::size_t used = 0;
    const std::uint64_t lo = std::stoull(s.substr(0, dots), &used);
    if (used != dots) throw std::invalid_argument("trailing");
    const std::string rest = s.substr(dots + 2);
    const std::uint64_t hi = std::stoull(rest, &used);
    if (used != rest.size() || s[0] == '-' || rest[0] == '-') throw std::invalid_argument("sign");
    if (lo > hi || hi - lo >= 100 || hi > (std::uint64_t{1} << 62))
      throw std::out_of_range("range");
    return {lo, hi};
  } catch (const std::exception&) {
    throw InputError("--seeds '" + s + "': expected A..B with 0 <= A <= B, at most 100 seeds");
  }
}

void register_study(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = eval_command(app)->add_subcommand(
      "study",
      "The paper's study (§4.3) on simulated participants: Figure 7A, Tables 1, 2 and 4, "
      "Figures 10 and 11 beside the paper's; writes results.md, results.json and SVG plots");
  auto a = std::make_shared<StudyArgs>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file with a study: block")->required();
  cmd->add_option("--participants", a->participants, "Participants of the base cohort (paper: 20)")
      ->check(CLI::Range(2, 10000));
  auto* seed_opt = cmd->add_option("--seed", a->seed, "Cohort seed")->check(seed_range());
  cmd->add_option("--seeds", a->seeds,
                  "Seeds A..B: one whole study per seed into OUT/seed_S, and seeds.md with every "
                  "figure's mean and range over them")
      ->excludes(seed_opt);
  cmd->add_option("--shard", a->shard, "Run participant range K of N (K/N); merge with eval merge");
  cmd->add_flag("--extended", a->extended,
                "Also Table 2: leave-one-participant-out on the cohort extended by the "
                "participants of the study block's `extended:` groups (each group's "
                "description says what its demonstrations show)");
  cmd->add_option("--models", a->models,
                  "Comma-separated classifiers of Tables 1-2 (default: study.models, else the "
                  "paper's eight); the study's classifier is always one");
  cmd->add_option("--threads", a->threads, "Worker threads (default: the machine's cores)")
      ->check(CLI::Range(1, 256));
  cmd->add_option("--out", a->out, "Output folder (default: out/TASK_study)");
  cmd->add_flag("--force", a->force, "Replace an earlier eval study's outputs in --out");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a]() -> int {
      const auto started = std::chrono::steady_clock::now();
      const auto [shard, shards] = parse_shard(a->shard);
      auto registry = load_registry(opts);
      TerminalProgress progress(opts);
      Pipeline pipeline = load_pipeline(a->pipeline, registry.get());
      StudySpec spec = study_spec(pipeline, *registry);
      std::vector<std::string> models;
      std::stringstream list(a->models);
      for (std::string m; std::getline(list, m, ',');)
        if (!m.empty()) models.push_back(m);
      set_study_models(spec, models, *registry, "--models");
      check_study_demonstrators(pipeline, *registry, spec, a->extended);
      std::pair<std::uint64_t, std::uint64_t> seeds{a->seed, a->seed};
      if (!a->seeds.empty()) {
        seeds = parse_seeds(a->seeds);
        if (shards != 1)
          throw InputError("--seeds runs whole studies: shard one seed with --seed and --shard");
      }
      const fs::path out =
          a->out.empty() ? fs::path("out") / (pipeline.task + "_study") : fs::path(a->out);
      prepare_study_out(out, a->force);
      confine_writes({out});
      Session session(pipeline, *registry, progress);
      CohortOptions co;
      co.pipeline_arg = a->pipeline;
      co.participants = a->participants;
      co.extended = a->extended;
      co.threads = a->threads;
      co.shard = shard;
      co.shards = shards;
      co.first_seed = seeds.first;
      co.last_seed = seeds.second;
      co.per_seed = !a->seeds.empty();
      const std::vector<CohortRun> runs =
          run_cohort_studies(session, *registry, spec, co, out, progress);
      const CohortRun& last = runs.back();
      std::map<std::string, double> train_seconds;
      for (const auto& r : runs)
        for (const auto& [m, t] : r.train_seconds) train_seconds[m] += t;
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      nlohmann::json j{{"ok", true},
                       {"out", out.string()},
                       {"seeds", runs.size()},
                       {"participants", last.base_jobs},
                       {"extended_folds", last.ext_jobs},
                       {"shard", a->shard},
                       {"threads", last.threads},
                       {"seconds", seconds},
                       {"train_seconds", train_seconds}};
      const int extra = last.results.extended_participants;
      std::ostringstream h;
      h << "eval study: participants " << last.first + 1 << "-" << last.last << " of "
        << a->participants
        << (extra > 0 ? " (+" + std::to_string(extra) + " for Table 2)" : std::string());
      if (runs.size() > 1) h << ", " << runs.size() << " seeds";
      h << " in " << seconds << " s on " << last.threads << " thread(s) -> "
        << (out / (runs.size() > 1 ? "seeds.md" : "results.md")) << "\n";
      emit(opts, j, h.str());
      return kOk;
    };
  });
}

}  // namespace

void register_eval_study(CLI::App& app, Options& opts, std::function<int()>& run) {
  register_study(app, opts, run);
}

}  // namespace ilbert::cli
