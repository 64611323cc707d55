// A world file (pipelines/worlds/*.yaml): the entities with their collision
// shapes, initial poses and randomisation ranges, and static fixtures. The
// kernel reads the parts every stage shares (shapes back the FCL feature kinds);
// sections only a backend understands stay in `sections` for it to validate.
#pragma once

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ilbert/error.hpp"
#include "ilbert/pose_track.hpp"

namespace ilbert {

/// A collision shape in the entity's frame, centred at `offset`.
/// box: size = full extents x y z; cylinder: radius, height (axis z);
/// sphere: radius; mesh: an OBJ/STL-like triangle file (path resolved).
struct Shape {
  enum class Kind { Box, Cylinder, Sphere, Mesh };
  Kind kind = Kind::Box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box extents
  double radius = 0.0;                             // cylinder, sphere
  double height = 0.0;                             // cylinder
  std::filesystem::path mesh;                      // mesh
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  bool hollow = false;  // an open container (trashcan): containment = inside its volume
  double wall = 0.005;  // hollow only: thickness of the walls and the bottom (metres)
};

struct WorldEntity {
  std::string name;
  std::optional<Shape> shape;  // hand landmarks have none
  Pose initial;
  Eigen::Vector3d randomize_lo = Eigen::Vector3d::Zero();  // added to initial position
  Eigen::Vector3d randomize_hi = Eigen::Vector3d::Zero();
  bool fixture = false;  // static (table, drop-off area)
  YAML::Node extra;      // backend-specific keys of this entity, validated by the backend
  SourceLocation where;
};

struct World {
  std::filesystem::path file;
  std::string name;
  std::vector<WorldEntity> entities;
  /// Every pose lies in this box (the file's `workspace`, or the entities'
  /// initial positions and randomisation ranges grown by 1 m): a pose
  /// outside is a backend fault, and no distance is plausible beyond its
  /// diagonal (feature_domain).
  Eigen::AlignedBox3d workspace;
  /// Top-level sections other than ilbert/name/entities (gripper, regions ...),
  /// each with its location, for the backend that reads them.
  std::map<std::string, YAML::Node> sections;

  const WorldEntity* find(const std::string& name) const;

  /// Reads and validates a world file. Throws InputErrors naming file:line:col.
  static World load(const std::filesystem::path& file);
};

}  // namespace ilbert
