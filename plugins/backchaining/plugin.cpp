// Planner plugin: the paper's Algorithm 2 (backchaining.hpp).
#include "backchaining/backchaining.hpp"
#include "ilbert/params.hpp"
#include "ilbert/planner.hpp"

#include <spdlog/spdlog.h>

namespace {

using namespace ilbert;

const Params<backchain::PlannerParams>& planner_params() {
  // clang-format off
  static const auto p = Params<backchain::PlannerParams>("backchaining params (paper Alg. 2)")
      .add("gaps", &backchain::PlannerParams::gaps, "A condition that no demonstrated action achieves (a step the person did not show) stays in the tree, unachieved: the run fails there and asks for the missing step. false: learning stops with 'no action achieves ...'.")
      .add("max_iterations", &backchain::PlannerParams::max_iterations, "Expansions and conflict moves before planning gives up with an error.").min(1)
      .add("post_conditions_left", &backchain::PlannerParams::post_conditions_left, "An action's Fallback first checks those of its post-conditions the enclosing guard needs (Figure 6A); false: only the condition it was added for (classic backchaining).")
      .add("prune", &backchain::PlannerParams::prune, "Remove action subtrees that never run in self-simulation from any start state.")
      .add("request_features", &backchain::PlannerParams::request_features, "Start the root sequence with a RequestFeatures step, as in Figure 6A.");
  // clang-format on
  return p;
}

class BackchainingPlanner : public Planner {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    planner_ = backchain::Backchainer(planner_params().read(params, context.where));
  }

  BehaviorTree build(const TaskModel& model) override {
    BehaviorTree tree = planner_.build(model);
    for (const auto& gap : planner_.stats().gaps)
      spdlog::warn("{}: the tree checks it there, and the run asks for the missing step", gap);
    return tree;
  }

  void grow(BehaviorTree& tree, NodeId failed, const TaskModel& model) override {
    planner_.grow(tree, failed, model);
  }

 private:
  backchain::Backchainer planner_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(BackchainingPlanner, "backchaining", "1.0.0", planner_params())
