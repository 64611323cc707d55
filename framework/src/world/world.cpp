// World::load: a world file read, checked against schemas/world.schema.json
// (embedded in the kernel), then checked for what a schema cannot say:
// positive sizes, the fields each shape kind needs, unique names, ranges in
// order. Every problem is reported, each at its line and column.
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "core/embedded_schemas.hpp"
#include "ilbert/files.hpp"
#include "ilbert/schema.hpp"
#include "ilbert/world.hpp"

namespace ilbert {

namespace fs = std::filesystem;

namespace {

// Shapes larger than this are a typo (1e308), not an object on a table; the
// same bound as every recorded coordinate (recording.cpp).
constexpr double kMaxExtent = 1000.0;

Eigen::Vector3d vector3(const YAML::Node& node) {
  return {node[0].as<double>(), node[1].as<double>(), node[2].as<double>()};
}

const JsonSchema& world_schema() {
  static const JsonSchema schema = JsonSchema::parse(k_world_schema, "world.schema.json");
  return schema;
}

// Collects problems; `raw` nodes carry the marks, so errors point at what the
// author wrote.
class Problems {
 public:
  explicit Problems(std::string file) : file_(std::move(file)) {}
  void add(const YAML::Node& at, const std::string& message) {
    errors_.emplace_back(location_of(at, file_), message);
  }
  void add_all(std::vector<InputError> errors) {
    for (auto& e : errors) errors_.push_back(std::move(e));
  }
  bool empty() const { return errors_.empty(); }
  void throw_if_any() {
    if (errors_.empty()) return;
    if (errors_.size() == 1) throw errors_.front();
    throw InputErrors(std::move(errors_));
  }

 private:
  std::string file_;
  std::vector<InputError> errors_;
};

// `raw` is the shape as written (for locations), `full` with defaults filled.
std::optional<Shape> read_shape(const YAML::Node& raw, const YAML::Node& full, const fs::path& dir,
                                const std::string& entity, Problems& problems) {
  Shape s;
  const std::string kind = full["kind"].as<std::string>();
  const std::string what = "entity '" + entity + "': " + kind + " ";
  auto positive = [&](const char* key) {
    if (!raw[key]) {
      problems.add(raw, what + "shape needs '" + key + "'");
      return 0.0;
    }
    const double v = raw[key].as<double>();
    if (!(v > 0.0))
      problems.add(raw[key],
                   what + "shape has a non-positive " + key + " (" + raw[key].Scalar() + ")");
    else if (!(v <= kMaxExtent))
      problems.add(raw[key], what + "shape's " + key + " " + raw[key].Scalar() +
                                 " is beyond 1000 m (a tabletop's objects are metres at most)");
    return v;
  };
  s.offset = vector3(full["offset"]);
  s.hollow = full["hollow"].as<bool>();
  s.wall = full["wall"].as<double>();
  if (kind == "box") {
    s.kind = Shape::Kind::Box;
    if (!raw["size"]) {
      problems.add(raw, what + "shape needs 'size'");
    } else {
      s.size = vector3(raw["size"]);
      for (int i = 0; i < 3; ++i)
        if (!(s.size[i] > 0.0))
          problems.add(raw["size"][i],
                       what + "shape has a non-positive size (" + raw["size"][i].Scalar() + ")");
        else if (!(s.size[i] <= kMaxExtent))
          problems.add(raw["size"][i], what + "shape's size " + raw["size"][i].Scalar() +
                                           " is beyond 1000 m (a tabletop's objects are metres "
                                           "at most)");
    }
  } else if (kind == "cylinder") {
    s.kind = Shape::Kind::Cylinder;
    s.radius = positive("radius");
    s.height = positive("height");
  } else if (kind == "sphere") {
    s.kind = Shape::Kind::Sphere;
    s.radius = positive("radius");
  } else {
    s.kind = Shape::Kind::Mesh;
    if (!raw["file"]) {
      problems.add(raw, what + "shape needs 'file'");
    } else {
      s.mesh = dir / raw["file"].as<std::string>();
      std::error_code ec;
      if (!fs::is_regular_file(s.mesh, ec))
        problems.add(raw["file"], what + "file not found: " + raw["file"].as<std::string>());
    }
  }
  if (s.hollow) {
    const YAML::Node at = raw["wall"] ? raw["wall"] : raw;
    if (s.kind != Shape::Kind::Box && s.kind != Shape::Kind::Cylinder) {
      problems.add(raw["hollow"], what + "shape cannot be hollow (only box and cylinder)");
    } else if (!(s.wall > 0.0)) {
      problems.add(at, what + "shape has a non-positive wall thickness");
    } else if ((s.kind == Shape::Kind::Box && s.size.allFinite() && s.size.minCoeff() > 0 &&
                (2 * s.wall >= std::min(s.size.x(), s.size.y()) || s.wall >= s.size.z())) ||
               (s.kind == Shape::Kind::Cylinder && s.radius > 0 && s.height > 0 &&
                (s.wall >= s.radius || s.wall >= s.height))) {
      problems.add(at, what + "shape's wall is as thick as the shape itself");
    }
  }
  for (const char* key : {"size", "radius", "height", "file"}) {
    const bool wanted =
        (kind == "box" && std::string(key) == "size") ||
        (kind == "cylinder" && (std::string(key) == "radius" || std::string(key) == "height")) ||
        (kind == "sphere" && std::string(key) == "radius") ||
        (kind == "mesh" && std::string(key) == "file");
    if (raw[key] && !wanted) problems.add(raw[key], what + "shape does not take '" + key + "'");
  }
  return s;
}

}  // namespace

const WorldEntity* World::find(const std::string& entity) const {
  for (const auto& e : entities)
    if (e.name == entity) return &e;
  return nullptr;
}

World World::load(const fs::path& path) {
  const fs::path file = fs::absolute(path).lexically_normal();
  const std::string where = file.string();
  const YAML::Node raw = load_yaml_file(file);
  if (!raw.IsMap()) throw InputError(SourceLocation{where, 1, 1}, "a world file is a YAML map");

  Problems problems(where);
  problems.add_all(world_schema().validate(raw, where));
  problems.throw_if_any();  // the checks below rely on the schema's types

  // Object sections absent from the file get their members' defaults too.
  YAML::Node prepared = YAML::Clone(raw);
  for (const char* section : {"gripper", "physics"})
    if (!prepared[section]) prepared[section] = YAML::Node(YAML::NodeType::Map);
  const YAML::Node full = world_schema().with_defaults(prepared);

  World world;
  world.file = file;
  world.name = full["name"].as<std::string>();
  std::set<std::string> names;
  for (std::size_t i = 0; i < raw["entities"].size(); ++i) {
    const YAML::Node r = raw["entities"][i];
    const YAML::Node f = full["entities"][i];
    WorldEntity e;
    e.name = f["name"].as<std::string>();
    e.where = location_of(r, where);
    if (!names.insert(e.name).second) problems.add(r["name"], "duplicate entity '" + e.name + "'");
    if (r["shape"])
      e.shape = read_shape(r["shape"], f["shape"], file.parent_path(), e.name, problems);
    e.initial.position = vector3(f["position"]);
    const YAML::Node q = f["orientation"];
    e.initial.orientation = Eigen::Quaterniond(q[3].as<double>(), q[0].as<double>(),
                                               q[1].as<double>(), q[2].as<double>());
    if (!(e.initial.orientation.norm() > 1e-9))
      problems.add(r["orientation"], "entity '" + e.name + "': orientation is a zero quaternion");
    else
      e.initial.orientation.normalize();
    if (r["randomize"]) {
      e.randomize_lo = vector3(f["randomize"]["lo"]);
      e.randomize_hi = vector3(f["randomize"]["hi"]);
      for (int k = 0; k < 3; ++k)
        if (e.randomize_lo[k] > e.randomize_hi[k])
          problems.add(r["randomize"]["lo"][k],
                       "entity '" + e.name + "': randomize lo " + r["randomize"]["lo"][k].Scalar() +
                           " is above hi " + r["randomize"]["hi"][k].Scalar());
    }
    e.fixture = f["fixture"].as<bool>();
    if (e.fixture && r["randomize"])
      problems.add(r["randomize"], "entity '" + e.name + "': a fixture cannot be randomised");
    e.extra = YAML::Node(YAML::NodeType::Map);
    if (r["grasp_width"]) {
      e.extra["grasp_width"] = f["grasp_width"];
      if (!e.shape)
        problems.add(r["grasp_width"], "entity '" + e.name + "': grasp_width needs a shape");
    }
    world.entities.push_back(std::move(e));
  }

  // The deepest node of raw.gripper.<key> the author wrote (for locations).
  auto written = [&](const char* key) {
    const YAML::Node section = raw["gripper"];
    if (!section || !section.IsMap()) return raw;
    return section[key] ? section[key] : section;
  };
  const YAML::Node gripper = full["gripper"];
  if (gripper["min_gap"].as<double>() >= gripper["stroke"].as<double>())
    problems.add(written("min_gap"), "gripper: min_gap must be below stroke");
  if (!(vector3(gripper["finger_axis"]).norm() > 1e-9))
    problems.add(written("finger_axis"), "gripper: finger_axis is a zero vector");
  if (raw["workspace"]) {
    world.workspace =
        Eigen::AlignedBox3d(vector3(raw["workspace"]["min"]), vector3(raw["workspace"]["max"]));
    for (int k = 0; k < 3; ++k)
      if (!(world.workspace.min()[k] < world.workspace.max()[k]))
        problems.add(raw["workspace"]["min"][k],
                     "workspace: min " + raw["workspace"]["min"][k].Scalar() +
                         " is not below max " + raw["workspace"]["max"][k].Scalar());
  } else {
    for (const auto& e : world.entities) {
      world.workspace.extend(e.initial.position + e.randomize_lo);
      world.workspace.extend(e.initial.position + e.randomize_hi);
    }
    if (world.workspace.isEmpty()) world.workspace.extend(Eigen::Vector3d::Zero());
    world.workspace.min().array() -= 1.0;
    world.workspace.max().array() += 1.0;
  }
  problems.throw_if_any();

  for (const auto& kv : full) {
    const std::string key = kv.first.as<std::string>();
    if (key != "ilbert" && key != "name" && key != "description" && key != "entities" &&
        key != "workspace")
      world.sections[key] = kv.second;
  }
  return world;
}

}  // namespace ilbert
