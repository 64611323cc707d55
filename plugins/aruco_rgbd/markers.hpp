// What the RGB-D renderer and the aruco_rgbd extractor share: which ArUco
// marker sits where on which entity, and the pinhole camera of a recording.
#pragma once

#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>
#include <opencv2/aruco.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ilbert/error.hpp"
#include "ilbert/params.hpp"
#include "ilbert/recording.hpp"
#include "ilbert/scene_renderer.hpp"
#include "ilbert/world.hpp"

namespace ilbert::rgbd {

/// One ArUco marker stuck on an entity. The marker is a flat square facing
/// along the entity's +z (up for an upright object); `offset` is the marker
/// centre in the entity frame, so entity = marker centre - R * offset.
struct MarkerSpec {
  std::string entity;
  int id = 0;
  double size = 0.05;  // side of the black square, metres (ArUco's markerLength)
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

/// The markers of a scene and their dictionary.
struct MarkerSet {
  std::string dictionary_name = "DICT_4X4_50";
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  std::vector<MarkerSpec> markers;

  /// The marker with ArUco id `id`, or null.
  const MarkerSpec* by_id(int id) const;
  /// The marker on `entity`, or null.
  const MarkerSpec* by_entity(const std::string& entity) const;
};

/// The OpenCV predefined dictionary named like its enum ("DICT_4X4_50").
/// Throws InputError at `where` for an unknown name, listing the known ones.
cv::Ptr<cv::aruco::Dictionary> dictionary_named(const std::string& name,
                                                const SourceLocation& where);

/// Reads `dictionary` and `markers` ({entity: {id, size, offset}}) from
/// validated params. An offset missing there comes from the world entity's
/// `marker_offset` key when `world` keeps one (WorldEntity::extra), else zero.
/// Throws InputError for duplicate ids or an id outside the dictionary.
MarkerSet read_marker_set(const YAML::Node& params, const SourceLocation& where,
                          const World* world);
/// The same from the two params read already.
MarkerSet read_marker_set(const std::string& dictionary, const YAML::Node& markers,
                          const SourceLocation& where, const World* world);

inline constexpr const char* kDefaultDictionary = "DICT_4X4_50";
/// The JSON Schema of `markers` ({entity: {id, size, offset}}).
extern const char* const kMarkersSchema;

/// Declares `dictionary` and `markers` in `p`: the extractor's and the
/// renderer's params share them, so both read one YAML anchor.
template <class T>
void add_marker_params(Params<T>& p, std::string T::*dictionary, ParamNode T::*markers) {
  // clang-format off
  p
      .add("dictionary", dictionary, "OpenCV predefined ArUco dictionary of every marker (cv::aruco::PREDEFINED_DICTIONARY_NAME without the prefix), e.g. DICT_4X4_50.")
      .raw("markers", markers, kMarkersSchema, "{}", "Marker on each tracked entity: entity name -> {id, size, offset}. Hand landmarks (glove or fingertip markers) are entities like any other.");
  // clang-format on
}

/// A recording's colour camera (the framework's, ilbert/scene_renderer.hpp).
using ilbert::PinholeCamera;

/// The synthetic scenes' camera (synthetic_rgbd's defaults): an Azure Kinect
/// colour camera at 1280x720 (fx = fy = 605) 85 cm above the table at
/// (0.40, -0.12), looking straight down, image right = world -y.
CameraIntrinsics overhead_kinect_camera();

/// The same camera at `scale` times the resolution (intrinsics scaled).
CameraIntrinsics scaled_intrinsics(const CameraIntrinsics& in, double scale);

}  // namespace ilbert::rgbd
