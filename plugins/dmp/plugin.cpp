// Motion learner plugin: discrete DMPs (dmp.hpp), one per action, learned
// from all of its demonstrated segments.
#include "dmp/dmp.hpp"
#include "ilbert/motion_learner.hpp"
#include "ilbert/params.hpp"

namespace {

using namespace ilbert;

const Params<dmp::DmpParams>& dmp_params() {
  using P = dmp::DmpParams;
  // clang-format off
  static const auto p = Params<P>("dmp params", "Discrete dynamical movement primitives, one per action, learned from its demonstrated segments (docs/algorithms.md).")
      .add("basis", &P::basis, "Gaussian basis functions of the forcing term per dimension (a learned motion keeps its own count).").min(2).max(200)
      .add("alpha", &P::alpha, "Decay of the canonical system tau ds = -alpha s: s falls to exp(-alpha) at the demonstrated duration.").above(0)
      .add("damping", &P::damping, "D of the transformation system; the stiffness K is D^2/4 (critically damped).").above(0)
      .add("smooth", &P::smooth, "Centred moving average (frames) of a demonstrated segment before it is differentiated: tracking jitter would dominate its acceleration.").min(1)
      .add("step_s", &P::step_s, "Integration step of a rollout, seconds.").above(0).max(0.05)
      .add("waypoint_s", &P::waypoint_s, "Time between two waypoints of a planned motion, seconds (before time scaling).").above(0).max(0.5)
      .add("goal_tolerance", &P::goal_tolerance, "A rollout goes on past the demonstrated duration (at most to twice it) until this close to the goal, metres; its last waypoint is the goal.").above(0).max(0.05)
      .add("pause_speed", &P::pause_speed, "A person's pause: the hand and the fingers slower than this (m/s, over pause_s/2) for at least pause_s; its frames are left out before fitting, so the robot does not replay the hesitation. 0: every frame is fitted.").min(0).max(1)
      .add("pause_s", &P::pause_s, "Shortest pause left out, seconds.").above(0).max(10);
  // clang-format on
  return p;
}

class DmpMotionLearner : public MotionLearner {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    p_ = dmp_params().read(params, context.where);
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
    return d.plan(start, limits);
  }

 private:
  dmp::DmpParams p_;
  SourceLocation where_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(DmpMotionLearner, "dmp", "1.0.0", dmp_params())
