// Action primitives: parameter parsing (JSON Schema per primitive, then the
// entity checks) and the robot's bounded-speed execution.
#include "tabletop_common/primitives.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "ilbert/schema.hpp"

namespace ilbert::tabletop {

namespace {

// Param schemas of the primitives (docs/simulator.md repeats them for people).
constexpr const char* kMoveToSchema = R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "type": "object", "additionalProperties": false,
  "properties": {
    "target": {"description": "Entity to move to (its current position, tracked while moving).", "type": "string"},
    "position": {"description": "Fixed world position to move to, instead of a target.", "type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
    "offset": {"description": "Added to the target position, world frame, metres.", "type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "default": [0, 0, 0]},
    "arc": {"description": "Lift of the path, arc * sin(pi s) at fraction s, never above the higher end, metres (carrying over a rim).", "type": "number", "minimum": 0, "default": 0},
    "speed": {"description": "Top speed, m/s; 0 = the gripper's max_speed.", "type": "number", "minimum": 0, "default": 0},
    "timeout_s": {"description": "FAILURE if not there after this long, seconds.", "type": "number", "exclusiveMinimum": 0, "default": 30}
  }
})json";

constexpr const char* kGraspSchema = R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "type": "object", "additionalProperties": false, "required": ["target"],
  "properties": {
    "target": {"description": "Entity to grasp; it must lie between the fingers when they close.", "type": "string"},
    "approach": {"description": "First move to target + offset (a robot that stopped at a pre-grasp pose, paper §4.3.3).", "type": "boolean", "default": false},
    "offset": {"description": "approach: grasp point relative to the target, metres.", "type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "default": [0, 0, 0]},
    "timeout_s": {"description": "FAILURE if not holding after this long, seconds.", "type": "number", "exclusiveMinimum": 0, "default": 10}
  }
})json";

constexpr const char* kReleaseSchema = R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "type": "object", "additionalProperties": false,
  "properties": {
    "gap": {"description": "Finger gap to open to, metres; 0 = the full stroke.", "type": "number", "minimum": 0, "default": 0},
    "wait_for_rest": {"description": "SUCCESS only once the released object has come to rest.", "type": "boolean", "default": true},
    "timeout_s": {"description": "FAILURE if not done after this long, seconds.", "type": "number", "exclusiveMinimum": 0, "default": 10}
  }
})json";

const JsonSchema& schema_of(PrimitiveKind kind) {
  static const std::map<PrimitiveKind, JsonSchema> schemas = [] {
    std::map<PrimitiveKind, JsonSchema> m;
    m.emplace(PrimitiveKind::MoveTo, JsonSchema::parse(kMoveToSchema, "move_to params"));
    m.emplace(PrimitiveKind::Grasp, JsonSchema::parse(kGraspSchema, "grasp params"));
    m.emplace(PrimitiveKind::Release, JsonSchema::parse(kReleaseSchema, "release params"));
    return m;
  }();
  return schemas.at(kind);
}

}  // namespace

Eigen::Vector3d PrimitiveSpec::goal(const Scene& scene) const {
  return (target >= 0 ? scene.pose(target).position : position) + offset;
}

PrimitiveSpec parse_primitive(const ActionSpec& action, const YAML::Node& overrides,
                              const SceneModel& model) {
  PrimitiveSpec spec;
  spec.action = action.name;
  spec.where = action.where;
  static const std::map<std::string, PrimitiveKind> kinds = {{"move_to", PrimitiveKind::MoveTo},
                                                             {"grasp", PrimitiveKind::Grasp},
                                                             {"release", PrimitiveKind::Release}};
  const auto kind = kinds.find(action.primitive);
  if (kind == kinds.end())
    throw InputError(action.where, "action '" + action.name + "': unknown primitive '" +
                                       action.primitive +
                                       "' (sim_tabletop has move_to, grasp, release)");
  spec.kind = kind->second;

  const YAML::Node own =
      action.params && action.params.IsMap() ? action.params : YAML::Node(YAML::NodeType::Map);
  const YAML::Node params = merge_yaml(own, overrides);
  const std::string& file = action.where.file;
  // The pipeline's own params first: their nodes carry the marks (merging
  // clones, and clones lose them); then what the overrides add.
  std::vector<InputError> errors = schema_of(spec.kind).validate(own, file);
  if (errors.empty()) errors = schema_of(spec.kind).validate(params, file);
  for (auto& e : errors) {  // name the action: schema paths are relative to its params
    std::string message = e.message();
    if (message.rfind("document: ", 0) == 0) message.erase(0, 10);  // the params themselves
    e = InputError(e.where().line > 0 ? e.where() : action.where,
                   "action '" + action.name + "' params: " + message);
  }
  if (!errors.empty()) {
    if (errors.size() == 1) throw errors.front();
    throw InputErrors(std::move(errors));
  }
  const YAML::Node full = schema_of(spec.kind).with_defaults(params);

  auto where_of = [&](const char* key) {
    const YAML::Node written =
        overrides && overrides.IsMap() && overrides[key] ? overrides[key] : own[key];
    SourceLocation at = location_of(written, file);
    return at.line > 0 ? at : action.where;
  };
  if (full["target"]) {
    const std::string name = full["target"].as<std::string>();
    spec.target = model.index(name);
    if (spec.target < 0)
      throw InputError(where_of("target"), "action '" + action.name + "': target entity '" + name +
                                               "' is not in the world " + model.file());
  }
  if (full["offset"]) spec.offset = read_vector3(full["offset"]);
  spec.timeout_s = full["timeout_s"].as<double>();
  switch (spec.kind) {
    case PrimitiveKind::MoveTo:
      if (full["target"] && full["position"])
        throw InputError(where_of("position"), "action '" + action.name +
                                                   "': move_to takes target or position, not both");
      if (!full["target"] && !full["position"])
        throw InputError(action.where,
                         "action '" + action.name + "': move_to needs target or position");
      if (full["position"]) spec.position = read_vector3(full["position"]);
      spec.arc = full["arc"].as<double>();
      spec.speed = full["speed"].as<double>();
      break;
    case PrimitiveKind::Grasp: {
      const SceneObject& o = model.objects()[spec.target];
      if (o.fixture || o.grasp_width <= 0.0)
        throw InputError(
            where_of("target"),
            "action '" + action.name + "': '" + o.name + "' cannot be grasped (" +
                (o.fixture ? "a fixture" : "no shape, or wider than the gripper's stroke") + ")");
      spec.approach = full["approach"].as<bool>();
      break;
    }
    case PrimitiveKind::Release:
      spec.gap = full["gap"].as<double>();
      spec.wait_for_rest = full["wait_for_rest"].as<bool>();
      if (spec.gap > model.gripper().stroke)
        throw InputError(where_of("gap"),
                         "action '" + action.name + "': gap is wider than the stroke");
      break;
  }
  return spec;
}

Eigen::Vector3d path_point(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double arc,
                           double s) {
  s = std::clamp(s, 0.0, 1.0);
  Eigen::Vector3d p = from + s * (to - from);
  // Lifted, but never above the higher end: the height stays monotone, so a
  // move's extremes are its ends, as they are for the humans' reaches.
  if (arc > 0.0)
    p.z() = std::min(p.z() + arc * std::sin(std::numbers::pi * s), std::max(from.z(), to.z()));
  return p;
}

double path_length(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double arc) {
  if (arc <= 0.0) return (to - from).norm();
  constexpr int kSegments = 16;  // < 0.5 % error for bulges up to the chord length
  double length = 0.0;
  Eigen::Vector3d previous = from;
  for (int k = 1; k <= kSegments; ++k) {
    const Eigen::Vector3d p = path_point(from, to, arc, static_cast<double>(k) / kSegments);
    length += (p - previous).norm();
    previous = p;
  }
  return length;
}

void FollowedPath::at(double time, Eigen::Vector3d& tcp_out, double& gap_out) const {
  if (t.empty()) return;
  if (time <= t.front() || t.size() == 1) {
    tcp_out = tcp.front();
    gap_out = gap.front();
    return;
  }
  if (time >= t.back()) {
    tcp_out = tcp.back();
    gap_out = gap.back();
    return;
  }
  const auto k = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin());
  const double u = (time - t[k - 1]) / std::max(t[k] - t[k - 1], 1e-12);
  tcp_out = tcp[k - 1] + u * (tcp[k] - tcp[k - 1]);
  gap_out = gap[k - 1] + u * (gap[k] - gap[k - 1]);
}

FollowedPath followed_path(const Trajectory& trajectory, const SceneModel& model) {
  FollowedPath p;
  if (!trajectory.frame.empty()) {
    p.frame = model.index(trajectory.frame);
    if (p.frame < 0)
      throw InputError("the trajectory of " + trajectory.action + " is relative to '" +
                       trajectory.frame + "', which is not in the world " + model.file());
  }
  if (trajectory.points.empty())
    throw InputError("the trajectory of " + trajectory.action + " has no waypoint");
  const GripperConfig& g = model.gripper();
  for (const auto& w : trajectory.points) {
    if (!w.position.allFinite() || !std::isfinite(w.t))
      throw InputError("the trajectory of " + trajectory.action + " has a non-finite waypoint");
    p.t.push_back(w.t);
    p.tcp.push_back(w.position - g.wrist_offset);
    p.gap.push_back(std::isfinite(w.aperture)
                        ? w.aperture * (g.stroke + 2.0 * g.pad) / g.reported_max_distance -
                              2.0 * g.pad
                        : std::nan(""));
  }
  return p;
}

RunningPrimitive::RunningPrimitive(const PrimitiveSpec& spec, Scene& scene, FollowedPath path)
    : spec_(&spec), path_(std::move(path)) {
  path_from_ = scene.tcp();
  if (path_->frame >= 0) frame_at_ = scene.pose(path_->frame).position;
  status_ = Status::Running;
}

bool RunningPrimitive::follow(Scene& scene, double dt) {
  const GripperConfig& g = scene.model().gripper();
  Eigen::Vector3d ref = scene.tcp();
  double gap = std::nan("");
  path_->at(elapsed_, ref, gap);
  // The frame is tracked while it lies on its own; once held it moves with
  // the gripper, and the path stays where the object was taken.
  if (path_->frame >= 0 && scene.held() != path_->frame)
    frame_at_ = scene.pose(path_->frame).position;
  ref += frame_at_;
  // The same limits as the straight moves: never faster than the top speed.
  const double top = spec_->speed > 0 ? spec_->speed : g.max_speed;
  const Eigen::Vector3d d = ref - scene.tcp();
  const double step = top * dt;
  scene.set_tcp(d.norm() <= step ? ref : Eigen::Vector3d(scene.tcp() + d * (step / d.norm())));
  bool fingers_there = true;
  // A move's primitive never acts on the gripper, and neither does its
  // learned motion: the fingers stay as the last grasp or release left them.
  // A person's reach closes the hand where the segment is cut, before the
  // grasp (a robot would arrive half shut), and a carry's fingers would let
  // the object slip.
  const bool fingers_stay = spec_->kind == PrimitiveKind::MoveTo;
  if (std::isfinite(gap) && !fingers_stay) {
    gap = std::clamp(gap, g.min_gap, g.stroke);  // a person's hand opens wider than the gripper
    // A grasp's fingers open as the person's did on the way and close as its
    // primitive closes, at its grasp point: a person's fingers close where
    // their own hand reaches around the object, not where the gripper's do.
    // A release's open as the person's did and never close again (a person
    // may let go with the hand barely open and half close it after); at the
    // path's end it opens as its primitive does.
    gap = std::max(gap, scene.gap());
    double next = gap;
    const double max_step = g.finger_speed * dt;
    next = std::clamp(next, scene.gap() - max_step, scene.gap() + max_step);
    // Fingers stop where they meet the target's sides (a grasp's approach).
    if (spec_->kind == PrimitiveKind::Grasp && spec_->target >= 0 &&
        scene.between_fingers(spec_->target))
      next = std::max(next, scene.model().objects()[spec_->target].grasp_width);
    scene.set_gap(next);
    if (spec_->kind == PrimitiveKind::Grasp && scene.held() < 0) scene.try_hold(spec_->target);
    fingers_there = std::abs(scene.gap() - gap) <= 1e-3 || spec_->kind == PrimitiveKind::Grasp;
  }
  return elapsed_ >= path_->t.back() && (scene.tcp() - ref).norm() <= g.position_tolerance &&
         fingers_there;
}

RunningPrimitive::RunningPrimitive(const PrimitiveSpec& spec, Scene& scene) : spec_(&spec) {
  path_from_ = scene.tcp();
  path_to_ = spec.kind == PrimitiveKind::Release ? scene.tcp() : spec.goal(scene);
  status_ = initial_status(scene);
}

Status RunningPrimitive::initial_status(const Scene& scene) const {
  const double tolerance = scene.model().gripper().position_tolerance;
  switch (spec_->kind) {
    case PrimitiveKind::MoveTo:
      return (spec_->goal(scene) - scene.tcp()).norm() <= tolerance ? Status::Success
                                                                    : Status::Running;
    case PrimitiveKind::Grasp:
      return scene.held() == spec_->target ? Status::Success : Status::Running;
    case PrimitiveKind::Release: {
      const double open = spec_->gap > 0 ? spec_->gap : scene.model().gripper().stroke;
      return scene.held() < 0 && scene.gap() >= open - 1e-9 && !scene.any_falling()
                 ? Status::Success
                 : Status::Running;
    }
  }
  return Status::Running;
}

bool RunningPrimitive::move(Scene& scene, const Eigen::Vector3d& goal, double arc, double dt) {
  const GripperConfig& g = scene.model().gripper();
  if ((goal - path_to_).norm() > g.position_tolerance) {
    // The target moved: a new path from where the gripper is (reactive).
    path_from_ = scene.tcp();
    path_to_ = goal;
    travelled_ = 0.0;
  }
  const double length = path_length(path_from_, path_to_, arc);
  double remaining = length - travelled_;
  if (remaining <= g.position_tolerance) {
    scene.set_tcp(path_to_);
    speed_ = 0.0;
    return true;
  }
  const double top = spec_->speed > 0 ? spec_->speed : g.max_speed;
  // Accelerate, cruise, and brake so as to stop at the goal (bounded jerk
  // would be smoother; bounded acceleration is what the features can see).
  speed_ = std::min(
      {speed_ + g.max_acceleration * dt, top, std::sqrt(2.0 * g.max_acceleration * remaining)});
  travelled_ += std::min(speed_ * dt, remaining);
  remaining = length - travelled_;
  if (remaining <= g.position_tolerance) {
    scene.set_tcp(path_to_);
    speed_ = 0.0;
    return true;
  }
  scene.set_tcp(path_point(path_from_, path_to_, arc, travelled_ / length));
  return false;
}

Status RunningPrimitive::advance(Scene& scene, double dt) {
  if (status_ != Status::Running) return status_;
  elapsed_ += dt;
  const GripperConfig& g = scene.model().gripper();
  if (path_ && !followed_) {
    // Along the learned motion first; then a move is done, a grasp
    // approaches its grasp point and closes, and a release lets go as below.
    followed_ = follow(scene, dt);
    if (followed_ && spec_->kind == PrimitiveKind::MoveTo) status_ = Status::Success;
    if (status_ == Status::Running && elapsed_ > spec_->timeout_s) status_ = Status::Failure;
    return status_;
  }
  switch (spec_->kind) {
    case PrimitiveKind::MoveTo:
      if (move(scene, spec_->goal(scene), spec_->arc, dt)) status_ = Status::Success;
      break;
    case PrimitiveKind::Grasp: {
      if (spec_->approach && !approached_) {
        approached_ = move(scene, spec_->goal(scene), 0.0, dt);
        break;
      }
      const int target = spec_->target;
      if (scene.held() == target) {
        scene.set_gap(scene.gap() - g.finger_speed * dt);  // squeeze the pads
        if (scene.gap() <= scene.model().objects()[target].grasp_width + 1e-9)
          status_ = Status::Success;
        break;
      }
      if (scene.held() >= 0) {  // holding something else
        status_ = Status::Failure;
        break;
      }
      double next = scene.gap() - g.finger_speed * dt;
      // Fingers stop where they meet the object's sides.
      if (scene.between_fingers(target))
        next = std::max(next, scene.model().objects()[target].grasp_width);
      scene.set_gap(next);
      if (scene.try_hold(target)) break;
      if (scene.gap() <= g.min_gap + 1e-9) status_ = Status::Failure;  // closed on nothing
      break;
    }
    case PrimitiveKind::Release: {
      // After a learned motion too: the gripper's open width is the robot's,
      // not a person's hand's (one that let go barely open left the gripper
      // half shut, and the next reach's open-hand condition failed).
      const double open = spec_->gap > 0 ? spec_->gap : g.stroke;
      scene.set_gap(std::min(open, scene.gap() + g.finger_speed * dt));
      if (scene.gap() >= open - 1e-9 && (!spec_->wait_for_rest || !scene.any_falling()))
        status_ = Status::Success;
      break;
    }
  }
  if (status_ == Status::Running && elapsed_ > spec_->timeout_s) status_ = Status::Failure;
  return status_;
}

}  // namespace ilbert::tabletop
