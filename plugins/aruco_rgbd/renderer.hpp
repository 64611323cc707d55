// The synthetic RGB-D scenes' renderer: the framework's SceneRenderer
// (ilbert/scene_renderer.hpp: the world's shapes, noise, motion blur) with
// the ArUco markers stuck on entities drawn on top as textured decals
// (OpenCV's own marker images). Ground truth for the extractor's tests. Of
// the hand only the glove patches carrying its markers are drawn (the hand
// never hides an object).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "aruco_rgbd/markers.hpp"
#include "ilbert/scene_renderer.hpp"
#include "ilbert/world.hpp"

namespace ilbert::rgbd {

using ilbert::EntityState;
using ilbert::RenderSettings;
using ilbert::states_at;

/// The decals of `markers` (each marker with its white quiet zone, in print
/// contrast), each followed by a glove patch under it when its entity has no
/// shape in `world`, in the markers' order.
std::vector<ScenePart> marker_parts(const World& world, const MarkerSet& markers);

class RgbdRenderer {
 public:
  /// Draws every shaped world entity (fixtures at their world pose unless a
  /// state names them) and every marker of `markers`.
  RgbdRenderer(const World& world, const MarkerSet& markers, const CameraIntrinsics& camera,
               RenderSettings settings);

  const CameraIntrinsics& camera() const { return scene_.camera(); }

  /// Renders one frame: `color` CV_8UC3 (BGR), `depth_mm` CV_16UC1 (0 = no
  /// return). Entities not in `states` stay where the world puts them.
  void render(const std::vector<EntityState>& states, cv::RNG& rng, cv::Mat& color,
              cv::Mat& depth_mm) const {
    scene_.render(states, rng, color, depth_mm);
  }

 private:
  SceneRenderer scene_;
};

}  // namespace ilbert::rgbd
