// The dry run after planning and G's order (dry_run.hpp).
#include "ilbert/dry_run.hpp"

#include <algorithm>
#include <numeric>

#include "session/backend_runner.hpp"

namespace ilbert {

DryRunReport dry_run(const LearnedModel& model, const std::vector<Demonstration>& demos,
                     const Pipeline& pipeline, const World* world, Backend& backend,
                     long max_ticks) {
  DryRunReport out;
  for (const auto& d : demos) {
    if (d.start.entities.empty()) continue;
    bool ready = false;
    const ExecutionReport r = tick_tree(
        pipeline, world, model, backend, [&] { ready = backend.reset_to(d.start); }, max_ticks,
        nullptr);
    if (!ready) break;  // the backend cannot set up a state: nothing to dry-run
    ++out.starts;
    if (r.status == Status::Success)
      ++out.reached;
    else
      out.failures.push_back(d.id + ": " + r.failure);
  }
  return out;
}

std::vector<GoalOrder> goal_orders(const TaskModel& model, const std::vector<Demonstration>& demos,
                                   const Pipeline& pipeline) {
  std::vector<GoalOrder> out{{"as learned", model.goal}};
  auto add = [&](const std::string& name, ConditionSet goal) {
    for (const auto& o : out)
      if (o.goal == goal) return;
    out.push_back({name, std::move(goal)});
  };
  auto is_hand = [&](const Condition& c) {
    const int f = pipeline.feature_index(model.features[static_cast<std::size_t>(c.feature)]);
    if (f < 0) return false;
    for (int e : pipeline.features[static_cast<std::size_t>(f)].operands)
      if (pipeline.entities[static_cast<std::size_t>(e)].hand) return true;
    return false;
  };
  ConditionSet world_first = model.goal;
  std::stable_partition(world_first.begin(), world_first.end(),
                        [&](const Condition& c) { return !is_hand(c); });
  add("world first", world_first);
  if (!demos.empty()) {
    // The frame from which each condition holds to the end of the first
    // demonstration (its last frame if it never holds for good).
    const FeatureSeries& fs = demos.front().features;
    std::vector<long> from(model.goal.size(), fs.frames());
    for (std::size_t g = 0; g < model.goal.size(); ++g) {
      const Condition& c = model.goal[g];
      long k = fs.frames();
      while (k > 0 && c.range.contains(fs.values(k - 1, c.feature))) --k;
      from[g] = k;
    }
    std::vector<std::size_t> order(model.goal.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return from[a] < from[b]; });
    ConditionSet demonstrated;
    for (std::size_t g : order) demonstrated.push_back(model.goal[g]);
    add("as demonstrated", demonstrated);
  }
  return out;
}

}  // namespace ilbert
