// Simulator speed (`make bench`): ticks per second of the trash world. A tick
// is what the runtime does per BT tick: observe the task's entities, update
// the running action, step the world by 1/30 s. Target: > 100,000 ticks/s.
#include <benchmark/benchmark.h>

#include "ilbert/pipeline.hpp"
#include "tabletop_common/demonstrator.hpp"
#include "tabletop_common/sim_backend.hpp"

using namespace ilbert;
using namespace ilbert::tabletop;

namespace {

const Pipeline& trash_pipeline() {
  static const Pipeline p = load_pipeline(
      std::filesystem::path(ILBERT_SOURCE_DIR) / "pipelines/trash_disposal.yaml", nullptr);
  return p;
}

// Whole episodes of the no-lid task, scripted in order, reset after each.
void BM_SimTabletopTicks(benchmark::State& state) {
  const Pipeline& pipeline = trash_pipeline();
  const auto model = SceneModel::from_world(World::load(pipeline.world));
  SimTabletop sim;
  sim.configure_with(YAML::Load("{}"), model, SourceLocation{});
  sim.bind_actions(pipeline.actions);
  std::vector<std::string> entities;
  for (const auto& e : pipeline.entities) entities.push_back(e.name);
  const std::vector<int> task = {
      pipeline.action_index("move_to_trash"), pipeline.action_index("grasp_trash"),
      pipeline.action_index("move_to_trashcan"), pipeline.action_index("release_trash")};
  std::uint64_t seed = 0;
  sim.reset(seed);
  std::size_t step = 0;
  Status status = sim.start(task[step]);
  long episodes = 0;
  for (auto _ : state) {
    const PoseFrame frame = sim.observe(entities);
    benchmark::DoNotOptimize(frame.poses.data());
    if (status == Status::Running) status = sim.update(task[step]);
    if (status != Status::Running) {
      if (++step == task.size()) {
        step = 0;
        ++episodes;
        sim.reset(++seed);
      }
      status = sim.start(task[step]);
    }
    sim.step(1.0 / 30.0);
  }
  state.counters["ticks/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["episodes"] = static_cast<double>(episodes);
}
BENCHMARK(BM_SimTabletopTicks);

// One careful demonstration (about 10 s at 30 fps), in memory.
void BM_SyntheticDemonstration(benchmark::State& state) {
  const Pipeline& pipeline = trash_pipeline();
  const auto model = SceneModel::from_world(World::load(pipeline.world));
  SyntheticDemos demos;
  demos.configure_with(YAML::Load("{}"), model, pipeline, SourceLocation{});
  DemoRequest request;
  request.seed = 1;
  const auto plans = demos.plan_cohort(request);
  std::uint64_t seed = 0;
  for (auto _ : state) {
    const Recording rec = demos.record(plans[seed % plans.size()], seed);
    benchmark::DoNotOptimize(rec.poses->data.data());
    ++seed;
  }
}
BENCHMARK(BM_SyntheticDemonstration)->Unit(benchmark::kMillisecond);

}  // namespace
