// Per-frame poses of the task's entities: what an extractor produces and a
// backend reports.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

namespace ilbert {

/// Position (metres) and orientation of one entity in the world frame.
/// A missing pose has NaN position; it is never silently zero.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Constant(std::nan(""));
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  bool valid() const { return position.allFinite(); }
};

/// frames x entities poses. Row f of `data` holds, for each entity e in
/// order, x y z qx qy qz qw at columns 7e..7e+6. Missing = NaN position.
struct PoseTrack {
  double fps = 30.0;
  std::vector<std::string> entities;
  Eigen::MatrixXd data;  // frames x 7*entities

  int frames() const { return static_cast<int>(data.rows()); }
  /// Index of `name` in entities, or -1.
  int entity_index(const std::string& name) const;
  Pose pose(int frame, int entity) const;
  void set_pose(int frame, int entity, const Pose& p);
  /// An empty track of `frames` frames with every pose missing.
  static PoseTrack missing(std::vector<std::string> entities, int frames, double fps);
};

/// Poses of all entities at one instant (a backend's world state). Indexed
/// like PoseTrack::entities.
struct PoseFrame {
  std::vector<std::string> entities;
  std::vector<Pose> poses;
};

}  // namespace ilbert
