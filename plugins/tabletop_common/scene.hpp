// The tabletop world state shared by the simulator backend and the synthetic
// demonstrators: objects with FCL shapes, a kinematic parallel gripper (the
// robot's, or the human's pinch during demonstrations), held objects that
// follow it, released objects that fall straight down until FCL reports
// contact. Nothing about a task is known here: names come from the world file.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ilbert/geometry.hpp"
#include "ilbert/world.hpp"
#include "tabletop_common/rng.hpp"

namespace ilbert::tabletop {

/// world.gripper (schemas/world.schema.json documents every field).
struct GripperConfig {
  Eigen::Vector3d home{0.3, 0.1, 0.4};
  double max_speed = 0.25;
  double max_acceleration = 1.0;
  double position_tolerance = 0.002;
  Eigen::Vector3d finger_axis = Eigen::Vector3d::UnitY();
  double stroke = 0.13;
  double min_gap = 0.0;
  double pad = 0.005;
  double finger_speed = 0.2;
  double grip_compliance = 0.004;
  double grasp_tolerance = 0.01;
  double reported_max_distance = 0.14;
  Eigen::Vector3d wrist_offset{0.0, 0.0, 0.09};
  bool reopen_on_loss = true;
};

/// world.physics.
struct PhysicsConfig {
  double gravity = 9.81;
  double fall_step = 0.01;
  double contact_resolution = 0.0005;
  double floor = -1.0;
};

struct SceneObject {
  std::string name;
  std::optional<CollisionShape> shape;
  bool fixture = false;
  Pose initial;
  Eigen::Vector3d randomize_lo = Eigen::Vector3d::Zero();
  Eigen::Vector3d randomize_hi = Eigen::Vector3d::Zero();
  double grasp_width = 0.0;  // finger gap when held; 0 = cannot be grasped
  SourceLocation where;
};

/// The immutable part of a scene, built once from a World.
class SceneModel {
 public:
  /// Throws InputError if the world's gripper/physics sections are unusable.
  static std::shared_ptr<const SceneModel> from_world(const World& world);

  const std::vector<SceneObject>& objects() const { return objects_; }
  /// Index of the object `name`, or -1.
  int index(const std::string& name) const;
  const GripperConfig& gripper() const { return gripper_; }
  const PhysicsConfig& physics() const { return physics_; }
  const std::string& file() const { return file_; }

 private:
  std::vector<SceneObject> objects_;
  GripperConfig gripper_;
  PhysicsConfig physics_;
  std::string file_;
};

/// Where an episode's objects start: the world's initial pose, optionally
/// replaced, plus a uniform offset in the world's (or a replaced) range.
struct StartOverride {
  int object = -1;
  std::optional<Eigen::Vector3d> position;
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> randomize;  // lo, hi
};

class Scene {
 public:
  explicit Scene(std::shared_ptr<const SceneModel> model);

  const SceneModel& model() const { return *model_; }

  /// New episode: objects at their start (randomised if `randomize`), settled
  /// onto what is below them; gripper at home, fully open, holding nothing.
  void reset(Rng& rng, bool randomize, const std::vector<StartOverride>& overrides = {});

  const Pose& pose(int object) const { return poses_[object]; }
  /// The position an object had at the start of this episode.
  const Eigen::Vector3d& start_position(int object) const { return start_[object]; }

  /// Teleports a movable object (a disturbance, or a demonstrator setting up
  /// the scene). It is let go if held, then falls from there.
  void place(int object, const Eigen::Vector3d& position);
  /// Places `object` centred above `support`'s top, so it falls onto it.
  void place_on(int object, int support, double drop_height);

  // --- gripper -----------------------------------------------------------
  const Eigen::Vector3d& tcp() const { return tcp_; }
  double gap() const { return gap_; }
  int held() const { return held_; }
  /// Moves the tool centre point (kinematic); a held object follows.
  void set_tcp(const Eigen::Vector3d& tcp);
  /// Sets the finger gap, clamped to [min_gap, stroke] and, while holding,
  /// to no less than the held object's width. Opening beyond the width plus
  /// the pads' compliance lets the object go: it falls.
  void set_gap(double gap);
  /// True if `object` lies between the fingers: the TCP is inside its box
  /// grown by grasp_tolerance.
  bool between_fingers(int object) const;
  /// Grasps `object` if it is between the fingers and the gap has closed to
  /// its width plus the pads' compliance. Returns whether it is held now.
  bool try_hold(int object);
  /// Lets go of the held object without moving the fingers (it falls).
  void drop_held();
  /// Takes the held object out of the gripper and puts it at `position`
  /// (paper §4.3.5, Figure 10); the gripper opens if reopen_on_loss.
  void take_held(const Eigen::Vector3d& position);

  /// Reported thumb-index distance: the landmark distance gap + 2 pad,
  /// scaled so the open gripper reads reported_max_distance (§4.3.3).
  double reported_finger_distance() const;
  Eigen::Vector3d wrist() const { return tcp_ + model_->gripper().wrist_offset; }
  Eigen::Vector3d thumb() const;
  Eigen::Vector3d index_finger() const;

  // --- physics -----------------------------------------------------------
  /// Advances falling objects by dt seconds.
  void step(double dt);
  bool falling(int object) const { return falling_[object]; }
  bool any_falling() const;

 private:
  void settle_all();    // let every unsupported object fall to rest at once
  void wake_resting();  // re-check supports after something moved
  void fall(int object, double dt);

  std::shared_ptr<const SceneModel> model_;
  std::vector<Pose> poses_;
  std::vector<Eigen::Vector3d> start_;
  std::vector<double> fall_speed_;
  std::vector<char> falling_;           // vector<bool> is slow to index in the hot loop
  std::vector<PlacedShape> obstacles_;  // scratch, reused every fall
  Eigen::Vector3d tcp_ = Eigen::Vector3d::Zero();
  double gap_ = 0.0;
  int held_ = -1;
  Eigen::Vector3d held_offset_ = Eigen::Vector3d::Zero();  // object - tcp
};

/// Reads a 3-vector from YAML [x, y, z].
Eigen::Vector3d read_vector3(const YAML::Node& node);

}  // namespace ilbert::tabletop
