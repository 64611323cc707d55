// Motion learner plugins learn how an action moves from its demonstrations:
// the hand's path during the action's segments, relative to the action's
// target entity, plus the gripper aperture. An action declaring
// `motion: learned` (or a motion learner's name) in the pipeline then follows
// the learned motion instead of its primitive's own path (docs/pipeline.md);
// its primitive still decides what the action does at the end (grasp,
// release) and when it succeeds. The in-tree plugin is `dmp` (discrete
// dynamical movement primitives, docs/algorithms.md).
#pragma once

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ilbert/plugin.hpp"
#include "ilbert/trajectory.hpp"

namespace ilbert {

/// One demonstrated occurrence of an action. Row k of `points` is frame k of
/// the segment: the hand landmark's (or the carried object's,
/// LearnedMotion::held) x y z relative to the frame entity, and
/// the finger aperture (NaN in every row if the pipeline has no finger
/// landmarks). Gaps of the tracking are already filled in.
struct MotionSample {
  std::string demo;  // the demonstration's id
  double fps = 30.0;
  Eigen::Matrix<double, Eigen::Dynamic, 4> points;
};

/// What was learned for one action (or for all bindings of a skill): one
/// entry of motions.yaml.
struct LearnedMotion {
  std::string name;    // the action's name, or the skill's for its bindings
  std::string plugin;  // the motion learner that learned it and plans it
  int segments = 0;    // demonstrated occurrences it was learned from
  /// Whose motion it is: empty, the hand's; else the entity the hand carries
  /// in every demonstrated segment (a skill's role as "{role}"), so that the
  /// robot puts the object where the people put it, whatever the offset of
  /// their hand from it (motions.hpp, plan_motion).
  std::string held;
  /// Whom it follows once it lets go: empty, nobody; else the entity (or
  /// "{role}") that the segment before it carried in every demonstration, for
  /// an action without a target that carries nothing itself (a release;
  /// motions.hpp, released_entity). Its path stays relative to where the
  /// hand started and moves with that entity once the entity lies on its
  /// own: the hand ends where the people's did relative to what they let go,
  /// however far the gripper dropped it.
  std::string follows;
  /// The plugin's own parameters (a DMP's weights ...), saved as they are.
  /// Treated as immutable once learned: a change makes a new node.
  YAML::Node params;
};

class MotionLearner : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::MotionLearner;

  /// Learns the motion of one action from `samples` (at least one, each of
  /// at least 2 frames). `previous` is Null, or this plugin's params learned
  /// before for the same action: the result then covers those demonstrations
  /// and `samples` together (an extra demonstration of refinement adds to
  /// the motion, it does not replace it). Throws InputError for samples it
  /// cannot learn from.
  virtual YAML::Node learn(const std::vector<MotionSample>& samples,
                           const YAML::Node& previous) const = 0;

  /// The learned motion from `start` (hand relative to the frame entity,
  /// aperture; NaN aperture: unknown) to its learned end, as waypoints
  /// (relative to the frame entity), time-scaled so that no waypoint pair
  /// exceeds `limits`. The first waypoint is `start` at t = 0, the last the
  /// learned goal. Throws InputError if `params` are not this plugin's.
  virtual std::vector<Waypoint> plan(const YAML::Node& params, const Eigen::Vector4d& start,
                                     const MotionLimits& limits) const = 0;
};

}  // namespace ilbert
