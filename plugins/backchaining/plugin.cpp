// Planner plugin: the paper's Algorithm 2 (backchaining.hpp).
#include "backchaining/backchaining.hpp"
#include "ilbert/planner.hpp"

#include <spdlog/spdlog.h>

namespace {

using namespace ilbert;

class BackchainingPlanner : public Planner {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    backchain::PlannerParams p;
    if (params["request_features"]) p.request_features = params["request_features"].as<bool>();
    if (params["post_conditions_left"])
      p.post_conditions_left = params["post_conditions_left"].as<bool>();
    if (params["prune"]) p.prune = params["prune"].as<bool>();
    if (params["max_iterations"]) p.max_iterations = params["max_iterations"].as<int>();
    if (params["gaps"]) p.gaps = params["gaps"].as<bool>();
    if (p.max_iterations < 1) throw InputError(context.where, "max_iterations must be at least 1");
    planner_ = backchain::Backchainer(p);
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

ILBERT_REGISTER_PLUGIN(BackchainingPlanner, "backchaining", "1.0.0", R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "title": "backchaining params (paper Alg. 2)",
  "type": "object",
  "additionalProperties": false,
  "properties": {
    "request_features": {"type": "boolean", "default": true, "description": "Start the root sequence with a RequestFeatures step, as in Figure 6A."},
    "post_conditions_left": {"type": "boolean", "default": true, "description": "An action's Fallback first checks those of its post-conditions the enclosing guard needs (Figure 6A); false: only the condition it was added for (classic backchaining)."},
    "prune": {"type": "boolean", "default": true, "description": "Remove action subtrees that never run in self-simulation from any start state."},
    "max_iterations": {"type": "integer", "minimum": 1, "default": 500, "description": "Expansions and conflict moves before planning gives up with an error."},
    "gaps": {"type": "boolean", "default": true, "description": "A condition that no demonstrated action achieves (a step the person did not show) stays in the tree, unachieved: the run fails there and asks for the missing step. false: learning stops with 'no action achieves ...'."}
  }
})json")
