#include "aruco_rgbd/markers.hpp"

#include <cmath>
#include <map>
#include <set>

#include "ilbert/schema.hpp"

namespace ilbert::rgbd {

const char* const kMarkersSchema = R"json({
      "type": "object",
      "additionalProperties": {
        "type": "object", "additionalProperties": false, "required": ["id"],
        "properties": {
          "id": {"description": "ArUco id in the dictionary.", "type": "integer", "minimum": 0},
          "size": {"description": "Side of the marker's black square, metres.", "type": "number", "exclusiveMinimum": 0, "default": 0.05},
          "offset": {"description": "Marker centre in the entity frame [x, y, z], metres (entity = marker - R offset). Absent: the world entity's marker_offset, else [0, 0, 0].",
                     "type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
        }
      }
    })json";

namespace {

const std::map<std::string, cv::aruco::PREDEFINED_DICTIONARY_NAME>& dictionaries() {
  using namespace cv::aruco;
  static const std::map<std::string, PREDEFINED_DICTIONARY_NAME> names{
      {"DICT_4X4_50", DICT_4X4_50},
      {"DICT_4X4_100", DICT_4X4_100},
      {"DICT_4X4_250", DICT_4X4_250},
      {"DICT_4X4_1000", DICT_4X4_1000},
      {"DICT_5X5_50", DICT_5X5_50},
      {"DICT_5X5_100", DICT_5X5_100},
      {"DICT_5X5_250", DICT_5X5_250},
      {"DICT_5X5_1000", DICT_5X5_1000},
      {"DICT_6X6_50", DICT_6X6_50},
      {"DICT_6X6_100", DICT_6X6_100},
      {"DICT_6X6_250", DICT_6X6_250},
      {"DICT_6X6_1000", DICT_6X6_1000},
      {"DICT_7X7_50", DICT_7X7_50},
      {"DICT_7X7_100", DICT_7X7_100},
      {"DICT_7X7_250", DICT_7X7_250},
      {"DICT_7X7_1000", DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", DICT_APRILTAG_36h11}};
  return names;
}

Eigen::Vector3d vector3(const YAML::Node& node) {
  return {node[0].as<double>(), node[1].as<double>(), node[2].as<double>()};
}

}  // namespace

cv::Ptr<cv::aruco::Dictionary> dictionary_named(const std::string& name,
                                                const SourceLocation& where) {
  const auto it = dictionaries().find(name);
  if (it == dictionaries().end()) {
    std::string known;
    for (const auto& [n, _] : dictionaries()) known += (known.empty() ? "" : ", ") + n;
    throw InputError(where, "unknown ArUco dictionary '" + name + "' (known: " + known + ")");
  }
  return cv::aruco::getPredefinedDictionary(it->second);
}

const MarkerSpec* MarkerSet::by_id(int id) const {
  for (const auto& m : markers)
    if (m.id == id) return &m;
  return nullptr;
}

const MarkerSpec* MarkerSet::by_entity(const std::string& entity) const {
  for (const auto& m : markers)
    if (m.entity == entity) return &m;
  return nullptr;
}

MarkerSet read_marker_set(const YAML::Node& params, const SourceLocation& where,
                          const World* world) {
  return read_marker_set(params["dictionary"].as<std::string>(kDefaultDictionary),
                         params["markers"], where, world);
}

MarkerSet read_marker_set(const std::string& dictionary, const YAML::Node& markers,
                          const SourceLocation& where, const World* world) {
  MarkerSet set;
  set.dictionary_name = dictionary;
  set.dictionary = dictionary_named(set.dictionary_name, where);
  std::set<int> ids;
  for (const auto& item : markers) {
    MarkerSpec m;
    m.entity = item.first.as<std::string>();
    const YAML::Node& spec = item.second;
    m.id = spec["id"].as<int>();
    m.size = spec["size"].as<double>(0.05);
    SourceLocation at = location_of(item.first, where.file);
    if (at.line == 0) at = where;
    if (m.id >= set.dictionary->bytesList.rows)
      throw InputError(at, "marker id " + std::to_string(m.id) + " of '" + m.entity +
                               "' is outside " + set.dictionary_name + " (ids 0.." +
                               std::to_string(set.dictionary->bytesList.rows - 1) + ")");
    if (!ids.insert(m.id).second)
      throw InputError(at, "marker id " + std::to_string(m.id) + " is used twice");
    if (spec["offset"]) {
      m.offset = vector3(spec["offset"]);
    } else if (world) {
      const WorldEntity* e = world->find(m.entity);
      if (e && e->extra && e->extra["marker_offset"]) m.offset = vector3(e->extra["marker_offset"]);
    }
    set.markers.push_back(m);
  }
  return set;
}

CameraIntrinsics overhead_kinect_camera() {
  CameraIntrinsics c;
  c.width = 1280;
  c.height = 720;
  c.fx = c.fy = 605.0;
  c.cx = 639.5;
  c.cy = 359.5;
  c.position = {0.40, -0.12, 0.85};
  // Camera x = world -y, camera y = world -x, camera z = world -z.
  c.orientation = Eigen::Quaterniond(0.0, std::sqrt(0.5), -std::sqrt(0.5), 0.0);
  return c;
}

CameraIntrinsics scaled_intrinsics(const CameraIntrinsics& in, double scale) {
  CameraIntrinsics out = in;
  out.width = static_cast<int>(std::lround(in.width * scale));
  out.height = static_cast<int>(std::lround(in.height * scale));
  out.fx = in.fx * scale;
  out.fy = in.fy * scale;
  // Pixel centres: (c + 0.5) * s - 0.5 keeps the optical axis on the same spot.
  out.cx = (in.cx + 0.5) * scale - 0.5;
  out.cy = (in.cy + 0.5) * scale - 0.5;
  return out;
}

}  // namespace ilbert::rgbd
