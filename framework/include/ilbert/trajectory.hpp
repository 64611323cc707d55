// A learned motion as a backend follows it: timed waypoints of the hand in
// the frame of the action's target entity, plus the gripper aperture.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ilbert {

/// One point of a trajectory. `position` is the hand landmark (the
/// pipeline's first hand entity, hand.wrist in the shipped tasks) relative to
/// the frame entity's position (world axes, metres); `aperture` the distance
/// of the two finger landmarks (metres, NaN: the action does not move the
/// fingers). `t` in seconds since the action started.
struct Waypoint {
  double t = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double aperture = 0.0;
};

/// What `Backend::start_following` receives. `frame` names the entity the
/// positions are relative to (its current position, tracked while the
/// backend follows, so the motion follows a target that moves); empty: the
/// world frame. The waypoints are already time-scaled to the backend's
/// MotionLimits; a backend still never exceeds its own limits.
struct Trajectory {
  std::string action;  // the task action it belongs to
  std::string motion;  // its motion's reference (motions.yaml key), for logs and the robot
  std::string frame;
  std::string hand;  // the landmark the positions are of (the pipeline's first hand entity)
  std::vector<Waypoint> points;

  double duration() const { return points.empty() ? 0.0 : points.back().t; }
};

/// The robot's limits a learned motion is time-scaled to. 0 = unknown (not
/// scaled on that quantity).
struct MotionLimits {
  double max_speed = 0.0;           // hand, m/s
  double max_acceleration = 0.0;    // hand, m/s^2
  double max_aperture_speed = 0.0;  // fingers opening or closing, m/s
};

}  // namespace ilbert
