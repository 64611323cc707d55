#include "aruco_rgbd/renderer.hpp"

#include <opencv2/aruco.hpp>

namespace ilbert::rgbd {

std::vector<ScenePart> marker_parts(const World& world, const MarkerSet& markers) {
  std::vector<ScenePart> parts;
  const int bits = markers.dictionary->markerSize;
  for (const auto& spec : markers.markers) {
    ScenePart decal;
    decal.kind = ScenePart::Kind::Decal;
    decal.entity = spec.entity;
    decal.offset = spec.offset;
    // Data bits, black border, white quiet zone: each level `cells` x k
    // pixels wide with a one-cell quiet zone.
    const int cells = bits + 4;
    for (int k : {1, 2, 3, 4, 6, 8, 12, 16, 24, 32}) {
      cv::Mat img;
      cv::aruco::drawMarker(markers.dictionary, spec.id, (bits + 2) * k, img, 1);
      cv::copyMakeBorder(img, img, k, k, k, k, cv::BORDER_CONSTANT, cv::Scalar(255));
      // Print contrast: ink is not black, paper not pure white.
      img.convertTo(img, CV_8U, (225.0 - 25.0) / 255.0, 25.0);
      decal.levels.push_back(img);
    }
    decal.half_side = spec.size / 2 * cells / (bits + 2);  // the quiet zone included
    const double half_side = decal.half_side;
    parts.push_back(std::move(decal));
    // A marker on something without a shape (a glove's landmark) sits on a
    // patch of glove, so depth around it is the hand's, not the table's.
    if (const WorldEntity* e = world.find(spec.entity); !e || !e->shape) {
      ScenePart glove;
      glove.kind = ScenePart::Kind::Box;
      glove.entity = spec.entity;
      glove.half = {1.4 * half_side, 1.4 * half_side, 0.006};
      glove.offset = spec.offset - Eigen::Vector3d(0, 0, 0.0065);
      glove.colour = cv::Vec3f(120, 150, 200);
      parts.push_back(std::move(glove));
    }
  }
  return parts;
}

RgbdRenderer::RgbdRenderer(const World& world, const MarkerSet& markers,
                           const CameraIntrinsics& camera, RenderSettings settings)
    : scene_(world, camera, settings, marker_parts(world, markers)) {}

}  // namespace ilbert::rgbd
