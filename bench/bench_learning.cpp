// Learning (Alg. 1 + Alg. 2) and ticking the learned tree, on the trash task
// and on a synthetic chain task scaled in actions, features and
// demonstrations. Targets (issue 3): the 3-demo trash case learns in under
// 10 ms; one tick of a 64-action tree costs under 2 microseconds.
#include <benchmark/benchmark.h>

#include "backchaining/backchaining.hpp"
#include "ilbert_conditions/condition_learning.hpp"
#include "support/trash_features.hpp"

using namespace ilbert;

namespace {

// Keeps every started action running: a steady-state tick walks from the
// root to the running action and re-checks all guards on the way.
class AlwaysRunning : public ActionRunner {
 public:
  Status start(int) override { return Status::Running; }
  Status update(int) override { return Status::Running; }
  void halt(int) override {}
};

std::vector<double> middle_of(const ConditionSet& set, std::size_t features) {
  std::vector<double> v(features, 0.0);
  for (const auto& c : set)
    v[static_cast<std::size_t>(c.feature)] = 0.5 * (c.range.lo + c.range.hi);
  return v;
}

void BM_LearnTrash(benchmark::State& state) {
  const auto demos = testing::make_trash_demos(3, 100);
  for (auto _ : state) {
    TaskModel m = conditions::ConditionLearning(testing::paper_params()).learn(demos);
    BehaviorTree t = backchain::Backchainer().build(m);
    benchmark::DoNotOptimize(t.nodes.data());
  }
}
BENCHMARK(BM_LearnTrash)->Unit(benchmark::kMillisecond);

void BM_ConditionsTrash(benchmark::State& state) {
  const auto demos = testing::make_trash_demos(3, 100);
  for (auto _ : state) {
    TaskModel m = conditions::ConditionLearning(testing::paper_params()).learn(demos);
    benchmark::DoNotOptimize(m.actions.data());
  }
}
BENCHMARK(BM_ConditionsTrash)->Unit(benchmark::kMillisecond);

// Args: actions, features, demonstrations.
void BM_LearnChain(benchmark::State& state) {
  const auto demos =
      testing::make_chain_demos(static_cast<int>(state.range(2)), static_cast<int>(state.range(0)),
                                static_cast<int>(state.range(1)), 7);
  std::size_t nodes = 0;
  for (auto _ : state) {
    TaskModel m = conditions::ConditionLearning(testing::paper_params()).learn(demos);
    BehaviorTree t = backchain::Backchainer().build(m);
    nodes = t.nodes.size();
    benchmark::DoNotOptimize(t.nodes.data());
  }
  state.counters["nodes"] = static_cast<double>(nodes);
}
BENCHMARK(BM_LearnChain)
    ->Unit(benchmark::kMillisecond)
    ->Args({8, 6, 3})  // the reference case: 3 demos x 8 actions x 6 features
    ->Args({16, 6, 3})
    ->Args({32, 6, 3})
    ->Args({64, 6, 3})
    ->Args({128, 6, 3})
    ->Args({256, 6, 3})
    ->Args({8, 16, 3})
    ->Args({8, 32, 3})
    ->Args({8, 64, 3})
    ->Args({8, 6, 10})
    ->Args({8, 6, 25})
    ->Args({8, 6, 50});

// One tick of the learned tree. Args: actions, features.
void BM_TickChain(benchmark::State& state) {
  const auto demos = testing::make_chain_demos(3, static_cast<int>(state.range(0)),
                                               static_cast<int>(state.range(1)), 7);
  const TaskModel m = conditions::ConditionLearning(testing::paper_params()).learn(demos);
  const BehaviorTree t = backchain::Backchainer().build(m);
  TreeExecutor ex(t, static_cast<int>(m.features.size()));
  AlwaysRunning runner;
  const auto features = middle_of(m.starts.front(), m.features.size());
  ex.tick(features.data(), runner);  // first action started, now steady state
  for (auto _ : state) benchmark::DoNotOptimize(ex.tick(features.data(), runner));
  state.counters["nodes"] = static_cast<double>(t.nodes.size());
  // The nodes one tick visits (the runtime's cost grows with these).
  state.counters["visited"] = static_cast<double>(ex.last_tick().visited);
}
BENCHMARK(BM_TickChain)
    ->Unit(benchmark::kNanosecond)
    ->Args({8, 6})
    ->Args({16, 6})
    ->Args({32, 6})
    ->Args({64, 6})
    ->Args({128, 6})
    ->Args({256, 6})
    ->Args({64, 16})
    ->Args({64, 64});

}  // namespace
