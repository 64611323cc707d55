// Motion learner plugin: discrete DMPs (dmp.hpp), one per action, learned
// from all of its demonstrated segments.
#include "dmp/dmp.hpp"
#include "ilbert/motion_learner.hpp"

namespace {

using namespace ilbert;

class DmpMotionLearner : public MotionLearner {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    p_.basis = params["basis"].as<int>();
    p_.alpha = params["alpha"].as<double>();
    p_.damping = params["damping"].as<double>();
    p_.smooth = params["smooth"].as<int>();
    p_.step_s = params["step_s"].as<double>();
    p_.waypoint_s = params["waypoint_s"].as<double>();
    p_.goal_tolerance = params["goal_tolerance"].as<double>();
    if (p_.step_s > p_.waypoint_s)
      throw InputError(context.where, "step_s must not exceed waypoint_s");
    where_ = context.where;
  }

  YAML::Node learn(const std::vector<MotionSample>& samples,
                   const YAML::Node& previous) const override {
    dmp::Dmp d =
        previous && !previous.IsNull() ? dmp::Dmp::from_yaml(previous, p_, where_) : dmp::Dmp(p_);
    d.add(samples);
    return d.to_yaml();
  }

  std::vector<Waypoint> plan(const YAML::Node& params, const Eigen::Vector4d& start,
                             const MotionLimits& limits) const override {
    const dmp::Dmp d = dmp::Dmp::from_yaml(params, p_, where_);
    return d.rollout(start, d.goal, limits);
  }

 private:
  dmp::DmpParams p_;
  SourceLocation where_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN(DmpMotionLearner, "dmp", "1.0.0", R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "type": "object", "additionalProperties": false,
  "properties": {
    "basis": {"description": "Gaussian basis functions of the forcing term per dimension (a learned motion keeps its own count).", "type": "integer", "minimum": 2, "maximum": 200, "default": 50},
    "alpha": {"description": "Decay of the canonical system tau ds = -alpha s: s falls to exp(-alpha) at the demonstrated duration.", "type": "number", "exclusiveMinimum": 0, "default": 5},
    "damping": {"description": "D of the transformation system; the stiffness K is D^2/4 (critically damped).", "type": "number", "exclusiveMinimum": 0, "default": 25},
    "smooth": {"description": "Centred moving average (frames) of a demonstrated segment before it is differentiated: tracking jitter would dominate its acceleration.", "type": "integer", "minimum": 1, "default": 5},
    "step_s": {"description": "Integration step of a rollout, seconds.", "type": "number", "exclusiveMinimum": 0, "maximum": 0.05, "default": 0.002},
    "waypoint_s": {"description": "Time between two waypoints of a planned motion, seconds (before time scaling).", "type": "number", "exclusiveMinimum": 0, "maximum": 0.5, "default": 0.02},
    "goal_tolerance": {"description": "A rollout goes on past the demonstrated duration (at most to twice it) until this close to the goal, metres; its last waypoint is the goal.", "type": "number", "exclusiveMinimum": 0, "maximum": 0.05, "default": 0.001}
  }
})json")
