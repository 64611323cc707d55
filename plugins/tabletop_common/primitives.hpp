// The action primitives of the tabletop world and their parameters. A
// pipeline maps each task action onto one of them:
//
//   move_to  target: ENTITY | position: [x,y,z]; offset: [dx,dy,dz] (0);
//            arc: m (0; lifts the path by arc sin(pi s), never above its
//            higher end, so the height changes monotonically);
//            speed: m/s (0 = the gripper's max_speed); timeout_s (30)
//   grasp    target: ENTITY; approach: bool (false: close where the gripper
//            is; true: first move to target + offset); offset (0); timeout_s (10)
//   release  gap: m (0 = the full stroke); wait_for_rest: bool (true: SUCCESS
//            only once the released object lies still); timeout_s (10)
//
// Each runs reactively: RUNNING while the gripper moves, SUCCESS at the goal,
// FAILURE on timeout or an impossible grasp; halting leaves the gripper where
// it is. The same descriptions drive the synthetic demonstrators, so the
// humans and the robot do the same thing unless a scenario says otherwise.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "ilbert/pipeline.hpp"
#include "ilbert/status.hpp"
#include "ilbert/trajectory.hpp"
#include "tabletop_common/scene.hpp"

namespace ilbert::tabletop {

enum class PrimitiveKind { MoveTo, Grasp, Release };

struct PrimitiveSpec {
  std::string action;  // the task action's name
  PrimitiveKind kind = PrimitiveKind::MoveTo;
  int target = -1;                                     // object index, -1 = position
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // move_to without target
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double arc = 0.0;
  double speed = 0.0;
  bool approach = false;
  double gap = 0.0;
  bool wait_for_rest = true;
  double timeout_s = 30.0;
  SourceLocation where;

  /// Where the tool centre point should end: target's position + offset.
  Eigen::Vector3d goal(const Scene& scene) const;
};

/// Parses `action` (its params merged with `overrides`, may be Null) against
/// the model's entities. Throws InputError at the action's location for an
/// unknown primitive, an unknown or ungraspable target, or bad params.
PrimitiveSpec parse_primitive(const ActionSpec& action, const YAML::Node& overrides,
                              const SceneModel& model);

/// The point of a move's path at fraction s in [0, 1]: the straight segment
/// from `from` to `to` lifted by arc * sin(pi s), capped at the higher end.
Eigen::Vector3d path_point(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double arc,
                           double s);
/// Length of that path (numerically, fine enough for speed control).
double path_length(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double arc);

/// A learned motion as the simulated robot follows it: TCP waypoints
/// (the hand landmark's minus its offset) relative to the frame object, and
/// finger gaps (NaN: the fingers stay), with their times.
struct FollowedPath {
  int frame = -1;  // object index; -1: world coordinates
  std::vector<double> t;
  std::vector<Eigen::Vector3d> tcp;
  std::vector<double> gap;
  /// The reference at `time` (clamped to the path), linearly interpolated.
  void at(double time, Eigen::Vector3d& tcp_out, double& gap_out) const;
};

/// Converts `trajectory` for the simulator: `wrist_offset` from the hand
/// landmark to the TCP, the aperture to a finger gap (the inverse of
/// Scene::reported_finger_distance). Throws InputError for an unknown frame.
FollowedPath followed_path(const Trajectory& trajectory, const SceneModel& model);

/// One primitive being executed by the simulated robot.
class RunningPrimitive {
 public:
  RunningPrimitive(const PrimitiveSpec& spec, Scene& scene);
  /// The primitive moving along `path` instead of its own straight path:
  /// the TCP tracks the path's reference (within max_speed, or the spec's
  /// speed), the fingers its gaps (within finger_speed; not in a move, whose
  /// primitive leaves the gripper alone, and in a grasp only as they open);
  /// at the path's end a grasp approaches its grasp point (with `approach`)
  /// and closes, and a release opens, as their primitives do.
  RunningPrimitive(const PrimitiveSpec& spec, Scene& scene, FollowedPath path);
  /// Advances the gripper by dt seconds; returns the status afterwards.
  Status advance(Scene& scene, double dt);
  Status status() const { return status_; }
  const PrimitiveSpec& spec() const { return *spec_; }
  double elapsed() const { return elapsed_; }

 private:
  // Moves the TCP along the path toward `goal`; true once there.
  bool move(Scene& scene, const Eigen::Vector3d& goal, double arc, double dt);
  // Follows path_ at elapsed_; true once at its end.
  bool follow(Scene& scene, double dt);
  Status initial_status(const Scene& scene) const;

  const PrimitiveSpec* spec_;
  Status status_ = Status::Running;
  double elapsed_ = 0.0;
  Eigen::Vector3d path_from_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d path_to_ = Eigen::Vector3d::Zero();
  double travelled_ = 0.0;
  double speed_ = 0.0;
  bool approached_ = false;
  bool followed_ = false;  // the learned motion's path is behind
  std::optional<FollowedPath> path_;
  Eigen::Vector3d frame_at_ = Eigen::Vector3d::Zero();  // the frame's position followed
};

}  // namespace ilbert::tabletop
