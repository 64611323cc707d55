// Learned motions (issue 28): learning the DMPs of a 3-demonstration task
// from its demonstrations (target: under 10 ms), one integration step of a
// learned DMP (target: under 1 microsecond), and planning one motion.
#include <benchmark/benchmark.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "dmp/dmp.hpp"
#include "ilbert/motions.hpp"
#include "ilbert/plugin_registry.hpp"
#include "ilbert/session.hpp"

using namespace ilbert;

namespace {

// The humanlike demonstrations of a task, prepared (extracted, segmented)
// once: what Session::learn hands to learn_motions.
struct TaskDemos {
  std::unique_ptr<PluginRegistry> registry = PluginRegistry::discover();
  NoProgress quiet;
  std::unique_ptr<Session> session;
  std::vector<Demonstration> demos;

  explicit TaskDemos(const std::string& task) {
    const std::filesystem::path source(ILBERT_SOURCE_DIR);
    Pipeline p = load_pipeline(source / "pipelines" / (task + ".yaml"), registry.get());
    use_learned_motions(p);
    session = std::make_unique<Session>(std::move(p), *registry, quiet);
    std::string tmpl =
        (std::filesystem::temp_directory_path() / "ilbert-bench-motion-XXXXXX").string();
    const std::filesystem::path dir = ::mkdtemp(tmpl.data());
    DemoRequest req;
    req.out_dir = dir / "recordings";
    req.participants = 1;
    req.demos_per_participant = 3;
    req.seed = 1;
    req.profile = "humanlike";
    demos = session->prepare_all(session->make_demos(req));
    std::filesystem::remove_all(dir);
  }
};

void learn_task(benchmark::State& state, const std::string& task) {
  TaskDemos t(task);
  const MotionLearners& learners = t.session->motion_learners();
  std::size_t motions = 0;
  for (auto _ : state) {
    const auto m = learn_motions(t.session->pipeline(), t.demos, learners);
    motions = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["motions"] = static_cast<double>(motions);
}

void BM_LearnMotionsTrash(benchmark::State& state) { learn_task(state, "trash_disposal"); }
BENCHMARK(BM_LearnMotionsTrash)->Unit(benchmark::kMillisecond);

void BM_LearnMotionsTower(benchmark::State& state) { learn_task(state, "tower"); }
BENCHMARK(BM_LearnMotionsTower)->Unit(benchmark::kMillisecond);

dmp::Dmp reach_dmp() {
  MotionSample s;
  s.fps = 30;
  s.points.resize(61, 4);
  for (int k = 0; k < 61; ++k) {
    const double u = k / 60.0, m = u * u * u * (10 - 15 * u + 6 * u * u);
    s.points.row(k) << 0.3 - 0.28 * m, 0.1 - 0.11 * m,
        0.4 - 0.37 * m + 0.05 * std::pow(std::sin(std::numbers::pi * u), 2), 0.14 - 0.06 * m;
  }
  dmp::Dmp d;
  d.add({s});
  return d;
}

// One step of the transformation and canonical systems (4 dimensions, the
// default 50 basis functions).
void BM_DmpStep(benchmark::State& state) {
  const dmp::Dmp d = reach_dmp();
  dmp::Dmp::State st{d.start, Eigen::Vector4d::Zero(), 1.0};
  long k = 0;
  for (auto _ : state) {
    d.step(st, d.start, d.goal, d.tau, 0.002);
    if (++k == 1000) {  // stay within the demonstrated phase
      st = dmp::Dmp::State{d.start, Eigen::Vector4d::Zero(), 1.0};
      k = 0;
    }
    benchmark::DoNotOptimize(st.x.data());
  }
}
BENCHMARK(BM_DmpStep);

// A whole plan: where along the learned motion the hand is, the rollout to
// convergence and time scaling, what an action's start costs.
void BM_DmpPlan(benchmark::State& state) {
  const dmp::Dmp d = reach_dmp();
  const MotionLimits limits{0.25, 1.0, 0.2};
  for (auto _ : state) {
    auto w = d.plan(d.start, limits);
    benchmark::DoNotOptimize(w.data());
  }
}
BENCHMARK(BM_DmpPlan)->Unit(benchmark::kMicrosecond);

}  // namespace
