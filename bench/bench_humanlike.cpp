// The humanlike sweep of docs/tasks.md (issue 24): `ilbert run PIPELINE
// --profile humanlike --seed S` with the pipeline's simulated teacher for
// seeds 1..10, each in a child process, beside the same sweep on the careful
// profile (the baseline on the same pipeline and seeds: learning, the
// rehearsal, the dry runs and the dialogue cost what the humanlike runs cost
// beyond it). Counters: successes of each sweep and the CPU seconds per run
// (user + system of the children, which a shared machine inflates less than
// the wall time).
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <array>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

constexpr std::array<const char*, 5> kPipelines{"trash_disposal", "tower", "sort", "clear_table",
                                                "pick_place"};
constexpr int kSeeds = 10;

double child_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

// Runs the sweep once; returns the successes, adds the children's CPU time.
int sweep(const std::string& pipeline, const std::string& profile, double& cpu) {
  const auto out = std::filesystem::temp_directory_path() / ("ilbert-bench-sweep-" + profile);
  int ok = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const std::string command = std::string(ILBERT_CLI) + " run " + ILBERT_SOURCE_DIR +
                                "/pipelines/" + pipeline + ".yaml --profile " + profile +
                                " --seed " + std::to_string(seed) + " --force --out " +
                                out.string() + " > /dev/null 2>&1";
    const double before = child_cpu_seconds();
    const int rc = std::system(command.c_str());
    cpu += child_cpu_seconds() - before;
    if (rc != -1 && WIFEXITED(rc) && WEXITSTATUS(rc) == 0) ++ok;
  }
  std::filesystem::remove_all(out);
  return ok;
}

void BM_HumanlikeSweep(benchmark::State& state) {
  const std::string pipeline = kPipelines.at(static_cast<std::size_t>(state.range(0)));
  state.SetLabel(pipeline);
  double humanlike_cpu = 0, careful_cpu = 0;
  int humanlike_ok = 0, careful_ok = 0;
  for (auto _ : state) {
    humanlike_ok = sweep(pipeline, "humanlike", humanlike_cpu);
    state.PauseTiming();
    careful_ok = sweep(pipeline, "careful", careful_cpu);
    state.ResumeTiming();
  }
  const double runs = static_cast<double>(kSeeds) * static_cast<double>(state.iterations());
  state.counters["humanlike_ok"] = humanlike_ok;
  state.counters["careful_ok"] = careful_ok;
  state.counters["cpu_s_per_run"] = humanlike_cpu / runs;
  state.counters["careful_cpu_s_per_run"] = careful_cpu / runs;
  state.counters["ratio"] = careful_cpu > 0 ? humanlike_cpu / careful_cpu : 0;
}

}  // namespace

BENCHMARK(BM_HumanlikeSweep)
    ->DenseRange(0, static_cast<int>(kPipelines.size()) - 1)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
