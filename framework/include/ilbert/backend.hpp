// Backend plugins are the world the tree acts in: a simulator or a robot.
// They report entity poses (hand.* mapped to the robot's gripper: wrist = end
// effector minus an offset, thumb/index = the two fingers, paper §4.3.3) and
// run the task's actions as reactive primitives.
#pragma once

#include <yaml-cpp/yaml.h>
#include <cstdint>
#include <string>
#include <vector>

#include "ilbert/pipeline.hpp"
#include "ilbert/plugin.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/status.hpp"
#include "ilbert/trajectory.hpp"

namespace ilbert {

class Backend : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::Backend;

  /// The task's actions, once after configure. Throws InputError (at the
  /// action's location) for an unknown primitive or bad primitive params.
  virtual void bind_actions(const std::vector<ActionSpec>& actions) = 0;

  /// Starts a new episode: draws the start state from `seed`.
  virtual void reset(std::uint64_t seed) = 0;

  /// Starts a new episode in a given state: the movable objects of `objects`
  /// (entities with a valid pose) where it says, everything else as reset()
  /// puts it, the robot at its home. For the rehearsal before planning
  /// (rehearsal.hpp): a simulator, or a robot's planning copy, replays a
  /// demonstration from where the person started it. Returns false if this
  /// backend cannot set up a state (a real robot): nothing is rehearsed.
  virtual bool reset_to(const PoseFrame& objects) {
    (void)objects;
    return false;
  }

  /// Current poses of `entities` (the pipeline's order).
  virtual PoseFrame observe(const std::vector<std::string>& entities) const = 0;

  /// Action `action` (index into the bound actions): start it, keep it
  /// going, or stop it. start/update return Running while busy, then Success
  /// or Failure. halt leaves the robot where it is.
  virtual Status start(int action) = 0;

  /// Learned motions (`motion:` of an action, motion_learner.hpp). Whether
  /// this backend can follow a trajectory; false: an action with a learned
  /// motion runs its primitive (the runtime says so once).
  virtual bool can_follow() const { return false; }
  /// Starts action `action` moving along `trajectory` (hand landmark and
  /// aperture, relative to trajectory.frame, tracked while moving) instead of
  /// its primitive's own path, within the same speed limits as its other
  /// primitives; the primitive still decides the end (a grasp closes on its
  /// target, a release lets go) and when it succeeds. Then update and halt
  /// as for start. Only called when can_follow(); throws InputError for a
  /// trajectory it cannot follow (an unknown frame entity).
  virtual Status start_following(int action, const Trajectory& trajectory) {
    (void)trajectory;
    return start(action);
  }
  /// The limits learned motions are time-scaled to before they are sent.
  virtual MotionLimits motion_limits() const { return {}; }

  virtual Status update(int action) = 0;
  virtual void halt(int action) = 0;

  /// Advances the world by dt seconds (a robot backend waits).
  virtual void step(double dt) = 0;
  virtual double time() const = 0;

  /// Ground truth for simulated teachers and evaluations: symbolic facts of
  /// the true state that a person at the table sees, computed from object and
  /// hand poses only, e.g. "held:trash", "on:lid:trashcan", "in:trash:trashcan",
  /// "near:hand:trash", "over:trash:trashcan", "open" (docs/refinement.md).
  /// Never the robot's internals such as where its next move would end.
  /// A real robot knows none and returns an empty list.
  virtual std::vector<std::string> facts() const { return {}; }

  /// What the scenario did to the world since the last reset, in order, one
  /// line each (e.g. "take_grasped trash during move_to_trashcan at 4.20 s"):
  /// only the disturbances that changed something (a take of a held object
  /// when nothing is held is none). Evaluations read it to tell a trial that
  /// met its disturbance from one that never got there (Figure 10). A real
  /// robot reports none.
  virtual std::vector<std::string> disturbances() const { return {}; }
};

}  // namespace ilbert
