// How a synthetic demonstrator's hand moves: the motion model. The task a
// demonstration shows (which objects are set up where, which actions in which
// order, with which targets) is the demonstrator's (demonstrator.hpp); the
// motion model only turns "move there", "close on that", "open", "hold still"
// into recorded frames of the scene. Two models: the robot-like primitive hand
// (primitive_motion.cpp) and a humanlike hand with via points, pauses,
// overshoots and re-grasps that puts the hand where a person would
// (humanlike_motion.cpp); the profile's `motion` trait chooses (make_motion).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <utility>
#include <vector>

#include "tabletop_common/profiles.hpp"
#include "tabletop_common/rng.hpp"
#include "tabletop_common/scene.hpp"

namespace ilbert::tabletop {

/// What one recorded column shows: an object (scene index) or a hand landmark.
enum class Landmark { Object, Wrist, Thumb, Index };
using RecordedColumns = std::vector<std::pair<Landmark, int>>;

/// One move of the task, with what it is for: the motion model decides where
/// the hand really goes. The primitive hand goes to `goal` (the robot's
/// primitive goal); the humanlike hand reaches for `grasp` at a point of its
/// own, or carries what it holds over `target` at a height of its own.
struct Reach {
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();  // the robot's goal (target + offset)
  double arc = 0.0;                                // the action's lift (primitives.hpp)
  int target = -1;                                 // the move's target object (-1: a position)
  int grasp = -1;         // the object the next action grasps (-1: not a reach for it)
  bool release = false;   // the next action releases what the hand holds
  int next_grasp = -1;    // the next object to grasp anywhere ahead (hand shape)
  bool way_back = false;  // the unlabelled way back after the task
};

class HandMotion {
 public:
  virtual ~HandMotion() = default;
  /// The hand at `tcp` (pinch point), open for the next object to grasp (-1: none).
  virtual void begin(const Eigen::Vector3d& tcp, int next_grasp) = 0;
  virtual void still(double seconds, int next_grasp) = 0;
  /// A reach, a transport or a free move (Reach says which).
  virtual void move(const Reach& reach) = 0;
  /// True if the hand is where it can close on `object` (`goal`: the robot's
  /// grasp point); otherwise a grasp first approaches.
  virtual bool ready_to_grasp(int object, const Eigen::Vector3d& goal) const = 0;
  /// Closes on the object; true if the scene holds it afterwards.
  virtual bool close_on(int object) = 0;
  /// Opens and watches what was let go land.
  virtual void open_up(int next_grasp) = 0;

  virtual Eigen::Vector3d tcp() const = 0;
  virtual int frames() const = 0;
  /// Per frame, per recorded column, the position (ground truth, no tracking noise).
  virtual const std::vector<std::vector<Eigen::Vector3d>>& recorded_frames() const = 0;
};

/// One recorded frame: per column, the object's position in `scene` or the
/// hand landmark of a hand whose pinch point is at `tcp`, wrist at `wrist`,
/// fingers `aperture` apart along `finger_axis`.
std::vector<Eigen::Vector3d> recorded_row(const Scene& scene, const RecordedColumns& columns,
                                          const Eigen::Vector3d& tcp, const Eigen::Vector3d& wrist,
                                          const Eigen::Vector3d& finger_axis, double aperture);

/// The motion model the profile names (`motion`: primitive | humanlike).
std::unique_ptr<HandMotion> make_motion(Scene& scene, const Profile& profile, Rng& rng, double fps,
                                        const Eigen::Vector3d& wrist_offset, double speed_factor,
                                        const RecordedColumns& recorded);

/// The robot-like careful hand: the robot's own primitives performed with the
/// profile's speed, path deviation, precision and tremor. Draws from `rng`.
std::unique_ptr<HandMotion> make_primitive_motion(Scene& scene, const Profile& profile, Rng& rng,
                                                  double fps, const Eigen::Vector3d& wrist_offset,
                                                  double speed_factor,
                                                  const RecordedColumns& recorded);

/// The humanlike hand (Profile::style, drawn per participant): via points,
/// varied approach directions, pauses, hesitation, overshoot and correction,
/// re-grasps, a missed first grasp, the hand left near the object.
std::unique_ptr<HandMotion> make_humanlike_motion(Scene& scene, const Profile& profile, Rng& rng,
                                                  double fps, const Eigen::Vector3d& wrist_offset,
                                                  double speed_factor,
                                                  const RecordedColumns& recorded);

}  // namespace ilbert::tabletop
