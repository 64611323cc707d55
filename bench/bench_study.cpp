// `ilbert eval study` on the paper's 20 participants (issue 13): the whole
// study with all eight classifiers in a child process, without Table 2
// (/20/0, target: under 10 minutes on a 2-core machine) and as `make results`
// runs it, with Table 2 on the cohort extended by the trash study block's 21
// participants (20 + 22 demonstrations; /20/1, target: under 15 minutes). `child_cpu_s` is the
// study's CPU time (user + system), which a shared machine inflates less than the wall time.
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

double child_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

void BM_EvalStudy(benchmark::State& state) {
  const auto out = std::filesystem::temp_directory_path() / "ilbert-bench-study";
  const std::string command = std::string(ILBERT_CLI) + " eval study " + ILBERT_SOURCE_DIR +
                              "/pipelines/trash_disposal.yaml --participants " +
                              std::to_string(state.range(0)) +
                              (state.range(1) > 0 ? " --extended" : "") +
                              " --seed 1 --force --out " + out.string() + " > /dev/null 2>&1";
  double cpu = 0;
  for (auto _ : state) {
    const double before = child_cpu_seconds();
    const int rc = std::system(command.c_str());
    cpu += child_cpu_seconds() - before;
    if (rc == -1 || !WIFEXITED(rc) || WEXITSTATUS(rc) != 0) {
      state.SkipWithError("eval study failed");
      break;
    }
  }
  std::filesystem::remove_all(out);
  state.counters["participants"] = static_cast<double>(state.range(0));
  state.counters["child_cpu_s"] = cpu / static_cast<double>(state.iterations());
  state.counters["extended"] = static_cast<double>(state.range(1));
  state.counters["target_s"] = state.range(1) > 0 ? 900 : 600;
}

}  // namespace

BENCHMARK(BM_EvalStudy)
    ->Args({20, 0})
    ->Args({20, 1})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
