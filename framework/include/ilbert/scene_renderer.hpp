// A pinhole RGB-D renderer of a world: ray casts the world's shapes (boxes,
// cylinders, open bins; fixtures as a cluttered patchwork) at the entities'
// states into an aligned colour and depth frame, with image noise, depth
// noise and motion blur proportional to each entity's image speed. The
// synthetic RGB-D recordings are made with it (aruco_rgbd adds its markers as
// textured parts), and the web pages show the simulator's state through it
// (an overview camera framed on the world). Lives in libilbert_scene, which
// links OpenCV; the kernel itself does not.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "ilbert/pose_track.hpp"
#include "ilbert/recording.hpp"
#include "ilbert/world.hpp"

namespace ilbert {

struct RenderSettings {
  double color_noise = 2.0;     // sd of the per-channel sensor noise, grey levels (0..255)
  double depth_noise = 0.0015;  // sd of the depth noise at 1 m, metres (grows linearly with z)
  bool motion_blur = true;
  double exposure = 1.0 / 60.0;  // shutter time, s: blur length = image speed * exposure
  int max_blur_samples = 48;     // samples along the longest blur streak
  // Fixtures (the table, mats) are drawn as a patchwork of cells this wide
  // (metres) with random brightness: clutter with edges and corners, as a
  // real table has, so detection costs what it costs on real frames. 0 = plain.
  double clutter_cell = 0.035;
};

/// One entity's state at the frame: pose plus world velocity (m/s) for the blur.
struct EntityState {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  bool visible = true;  // false: not drawn (a missing pose)
};

/// The states of every entity of `track` at `frame`: poses, velocities by
/// central difference (the middle of the exposure), missing = not drawn.
std::vector<EntityState> states_at(const PoseTrack& track, int frame);

/// A colour camera: intrinsics and world_T_camera (OpenCV axes: x right,
/// y down, z forward).
class PinholeCamera {
 public:
  explicit PinholeCamera(const CameraIntrinsics& intrinsics);

  const CameraIntrinsics& intrinsics() const { return in_; }
  int width() const { return in_.width; }
  int height() const { return in_.height; }
  cv::Matx33d matrix() const;

  Eigen::Vector3d to_camera(const Eigen::Vector3d& world) const { return camera_T_world_ * world; }
  Eigen::Vector3d to_world(const Eigen::Vector3d& camera) const { return world_T_camera_ * camera; }
  const Eigen::Isometry3d& world_T_camera() const { return world_T_camera_; }
  /// Pixel of a camera-frame point (z > 0 assumed).
  Eigen::Vector2d project_camera(const Eigen::Vector3d& p) const {
    return {in_.fx * p.x() / p.z() + in_.cx, in_.fy * p.y() / p.z() + in_.cy};
  }
  /// Camera-frame point at pixel (u, v) and depth z (metres, along the axis).
  Eigen::Vector3d back_project(double u, double v, double z) const {
    return {(u - in_.cx) * z / in_.fx, (v - in_.cy) * z / in_.fy, z};
  }
  /// Unit ray through pixel (u, v), camera frame.
  Eigen::Vector3d ray(double u, double v) const {
    return Eigen::Vector3d((u - in_.cx) / in_.fx, (v - in_.cy) / in_.fy, 1.0).normalized();
  }

 private:
  CameraIntrinsics in_;
  Eigen::Isometry3d world_T_camera_;
  Eigen::Isometry3d camera_T_world_;
};

/// Something drawn beside the world's shapes, carried by an entity (at its
/// state, else at its world pose; an entity the world does not know is drawn
/// only while a state names it).
struct ScenePart {
  enum class Kind {
    Box,    // a box of half extents `half`, plain `colour`
    Decal,  // a flat textured square facing the entity's +z (a printed marker)
  };
  Kind kind = Kind::Box;
  std::string entity;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // centre in the entity frame
  Eigen::Vector3d half = Eigen::Vector3d::Zero();    // Box
  cv::Vec3f colour{200, 200, 200};                   // Box, BGR 0..255
  /// Decal: half the side of the square, and its grey image (CV_8U) at
  /// several resolutions, ascending: the level closest to the on-screen size
  /// is sampled bilinearly (no aliasing at 20 px). A decal wins a depth tie
  /// with the surface it lies on (within 2 mm).
  double half_side = 0;
  std::vector<cv::Mat> levels;
};

class SceneRenderer {
 public:
  /// Draws every shaped world entity (fixtures at their world pose unless a
  /// state names them; meshes are not drawn), then `parts` in their order.
  SceneRenderer(const World& world, const CameraIntrinsics& camera, RenderSettings settings,
                std::vector<ScenePart> parts = {});
  ~SceneRenderer();
  SceneRenderer(SceneRenderer&&) noexcept;

  const CameraIntrinsics& camera() const;

  /// Renders one frame: `color` CV_8UC3 (BGR), `depth_mm` CV_16UC1 (0 = no
  /// return). Entities not in `states` stay where the world puts them.
  /// Frames are rendered one at a time (internal buffers are reused), so
  /// concurrent calls wait for each other.
  void render(const std::vector<EntityState>& states, cv::RNG& rng, cv::Mat& color,
              cv::Mat& depth_mm) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What an overview camera must see of `world`: every shaped entity's box at
/// its initial pose and across its randomisation range, and the boxes of
/// what is not a fixture also carried, `lift` above the top of the tallest
/// shape (objects are carried over everything).
Eigen::AlignedBox3d scene_extent(const World& world, double lift = 0.3);

/// A fixed camera that sees every corner scene_extent(world) is made of
/// (not the box's own corners, which would frame air): from behind the
/// robot's side of the table (world -x, image right = world -y), looking down
/// at `pitch_deg` below the horizon, at `width` x `height` pixels, as close
/// as keeps each of them `margin` (a fraction of the image) inside the
/// image (`lift` as for scene_extent), centred (the principal point moved, not the
/// camera turned). Derived from the world alone, never from a task.
CameraIntrinsics overview_camera(const World& world, int width, int height, double pitch_deg = 50.0,
                                 double margin = 0.04, double lift = 0.3);

}  // namespace ilbert
