// A pinhole RGB-D renderer for synthetic demonstrations: ray casts the world's
// shapes (boxes, cylinders, open bins) and the ArUco markers stuck on entities
// (OpenCV's own marker images) into an aligned colour and depth frame, with
// image noise, depth noise and motion blur proportional to each entity's image
// speed. Ground truth for the extractor's tests. Of the hand only the glove
// patches carrying its markers are drawn (the hand never hides an object).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "aruco_rgbd/markers.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/world.hpp"

namespace ilbert::rgbd {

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

class RgbdRenderer {
 public:
  /// Draws every shaped world entity (fixtures at their world pose unless a
  /// state names them) and every marker of `markers`.
  RgbdRenderer(const World& world, const MarkerSet& markers, const CameraIntrinsics& camera,
               RenderSettings settings);
  ~RgbdRenderer();
  RgbdRenderer(RgbdRenderer&&) noexcept;

  const CameraIntrinsics& camera() const;

  /// Renders one frame: `color` CV_8UC3 (BGR), `depth_mm` CV_16UC1 (0 = no
  /// return). Entities not in `states` stay where the world puts them.
  void render(const std::vector<EntityState>& states, cv::RNG& rng, cv::Mat& color,
              cv::Mat& depth_mm) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ilbert::rgbd
