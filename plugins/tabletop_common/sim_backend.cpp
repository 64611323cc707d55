// sim_tabletop: episode state, action dispatch, scenarios' deviations and
// disturbances.
#include "tabletop_common/sim_backend.hpp"

#include <cmath>
#include <cstdio>

#include "ilbert/schema.hpp"

namespace ilbert::tabletop {

const char* const kSimTabletopSchema = R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "title": "sim_tabletop params",
  "description": "Tabletop simulator backend. Deviations of a real robot and disturbances are off by default; scenarios switch them on (docs/simulator.md).",
  "type": "object",
  "additionalProperties": false,
  "properties": {
    "world": {"description": "World file relative to the pipeline file; empty = the pipeline's world.", "type": "string", "format": "path", "default": ""},
    "randomize_start": {"description": "Draw each episode's start from the world's randomize ranges (as the demonstrators place objects); false = the world's initial poses.", "type": "boolean", "default": true},
    "start": {
      "description": "Per-entity start overrides, e.g. {cube: {position: [0.45, 0.6, 0.05], randomize: {lo: [0,0,0], hi: [0,0,0]}}} (an object outside the demonstrated area).",
      "type": "object", "default": {},
      "additionalProperties": {
        "type": "object", "additionalProperties": false,
        "properties": {
          "position": {"description": "Start position replacing the world's initial one, metres.", "type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
          "randomize": {"description": "Uniform offset range replacing the world's.", "type": "object", "additionalProperties": false, "required": ["lo", "hi"],
                        "properties": {"lo": {"description": "Lowest offset per axis.", "type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                                       "hi": {"description": "Highest offset per axis.", "type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}}}
        }
      }
    },
    "action_overrides": {
      "description": "Per-action primitive params merged over the pipeline's, the robot's deviations from the humans: e.g. {move_to_cube: {offset: [0, 0, 0.14]}, grasp_cube: {approach: true}} (a pre-grasp pose, paper §4.3.3).",
      "type": "object", "default": {},
      "additionalProperties": {"type": "object"}
    },
    "disturbances": {
      "description": "Scripted changes during an episode, each fired once.",
      "type": "array", "default": [],
      "items": {
        "type": "object", "additionalProperties": false, "required": ["kind"],
        "properties": {
          "kind": {"description": "take_grasped: the held object is taken out of the gripper and put at `to` (default: where it started; Figure 10). drop_grasped: the held object slips and falls. move: `entity` is put at `to`. place_on: `entity` is put on top of `on`.",
                   "type": "string", "enum": ["take_grasped", "drop_grasped", "move", "place_on"]},
          "entity": {"description": "move, place_on: the entity moved.", "type": "string", "default": ""},
          "on": {"description": "place_on: the entity it is put on.", "type": "string", "default": ""},
          "to": {"description": "move, take_grasped: position, metres; empty = the entity's start position.", "type": "array", "items": {"type": "number"}, "default": []},
          "during": {"description": "Fire while this action runs, after_s after it started; empty = after_s after reset (0 = part of the start state).", "type": "string", "default": ""},
          "after_s": {"description": "Delay, seconds.", "type": "number", "minimum": 0, "default": 0},
          "drop_height": {"description": "place_on: height above the support it is let go from, metres.", "type": "number", "minimum": 0, "default": 0.02}
        }
      }
    },
    "observation_noise": {"description": "Standard deviation of the Gaussian noise on every reported position, metres (0: exact state).", "type": "number", "minimum": 0, "default": 0},
    "hand_landmarks": {
      "description": "Pipeline names of the hand landmarks mapped to the gripper: wrist = TCP + wrist_offset, thumb and index = the two fingers.",
      "type": "object", "additionalProperties": false, "default": {},
      "properties": {
        "wrist": {"description": "Wrist landmark name.", "type": "string", "default": "hand.wrist"},
        "thumb": {"description": "Thumb landmark name.", "type": "string", "default": "hand.thumb"},
        "index": {"description": "Index-finger landmark name.", "type": "string", "default": "hand.index"}
      }
    }
  }
})json";

namespace {

const JsonSchema& params_schema() {
  static const JsonSchema schema = JsonSchema::parse(kSimTabletopSchema, "sim_tabletop params");
  return schema;
}

// with_defaults fills an absent object with its `default` ({}) but not that
// object's own members; a second pass does (nesting here is two deep).
YAML::Node filled(const YAML::Node& params) {
  return params_schema().with_defaults(params_schema().with_defaults(params));
}

SourceLocation located(const YAML::Node& node, const SourceLocation& fallback) {
  SourceLocation at = location_of(node, fallback.file);
  return at.line > 0 ? at : fallback;
}

}  // namespace

void SimTabletop::configure(const YAML::Node& params, const PluginContext& context) {
  const YAML::Node full = filled(params);
  std::filesystem::path world_file;
  if (const std::string w = full["world"].as<std::string>(); !w.empty())
    world_file = context.base_dir / w;
  else if (context.pipeline)
    world_file = context.pipeline->world;
  if (world_file.empty())
    throw InputError(context.where,
                     "sim_tabletop needs a world: the pipeline's `world` or param `world`");
  configure_with(full, SceneModel::from_world(World::load(world_file)), context.where);
}

void SimTabletop::configure_with(const YAML::Node& params, std::shared_ptr<const SceneModel> model,
                                 const SourceLocation& where) {
  params_ = filled(params);
  where_ = where;
  model_ = std::move(model);
  scene_ = std::make_unique<Scene>(model_);
  randomize_start_ = params_["randomize_start"].as<bool>();
  observation_noise_ = params_["observation_noise"].as<double>();
  const YAML::Node hand = params_["hand_landmarks"];
  hand_.wrist = hand["wrist"].as<std::string>();
  hand_.thumb = hand["thumb"].as<std::string>();
  hand_.index = hand["index"].as<std::string>();

  auto entity = [&](const YAML::Node& name_node, const char* role) {
    const std::string name = name_node.as<std::string>();
    const int i = model_->index(name);
    if (i < 0)
      throw InputError(located(name_node, where_), std::string("sim_tabletop: ") + role +
                                                       " entity '" + name +
                                                       "' is not in the world " + model_->file());
    return i;
  };
  start_.clear();
  for (const auto& kv : params_["start"]) {
    StartOverride o;
    o.object = entity(kv.first, "start");
    if (model_->objects()[o.object].fixture)
      throw InputError(located(kv.first, where_), "sim_tabletop: start: '" +
                                                      kv.first.as<std::string>() +
                                                      "' is a fixture, it does not move");
    if (kv.second["position"]) o.position = read_vector3(kv.second["position"]);
    if (kv.second["randomize"])
      o.randomize = std::pair{read_vector3(kv.second["randomize"]["lo"]),
                              read_vector3(kv.second["randomize"]["hi"])};
    start_.push_back(o);
  }
  disturbances_.clear();
  for (const auto& item : params_["disturbances"]) {
    Disturbance d;
    const std::string kind = item["kind"].as<std::string>();
    d.kind = kind == "take_grasped"   ? Disturbance::Kind::TakeGrasped
             : kind == "drop_grasped" ? Disturbance::Kind::DropGrasped
             : kind == "move"         ? Disturbance::Kind::Move
                                      : Disturbance::Kind::PlaceOn;
    const bool needs_entity =
        d.kind == Disturbance::Kind::Move || d.kind == Disturbance::Kind::PlaceOn;
    if (needs_entity) {
      if (item["entity"].as<std::string>().empty())
        throw InputError(located(item, where_),
                         "sim_tabletop: disturbance " + kind + " needs `entity`");
      d.entity = entity(item["entity"], "disturbance");
      if (model_->objects()[d.entity].fixture || !model_->objects()[d.entity].shape)
        throw InputError(located(item["entity"], where_),
                         "sim_tabletop: disturbance " + kind + ": '" +
                             item["entity"].as<std::string>() + "' is a fixture or has no shape");
    }
    if (d.kind == Disturbance::Kind::PlaceOn) {
      if (item["on"].as<std::string>().empty())
        throw InputError(located(item, where_), "sim_tabletop: disturbance place_on needs `on`");
      d.support = entity(item["on"], "disturbance");
    }
    if (item["to"].size() == 3) {
      d.to = read_vector3(item["to"]);
    } else if (item["to"].size() != 0) {
      throw InputError(located(item["to"], where_),
                       "sim_tabletop: disturbance `to` needs [x, y, z]");
    }
    d.during = item["during"].as<std::string>();
    d.during_where = located(item["during"], located(item, where_));
    d.after_s = item["after_s"].as<double>();
    d.drop_height = item["drop_height"].as<double>();
    disturbances_.push_back(d);
  }
  fired_.assign(disturbances_.size(), 0);
}

void SimTabletop::bind_actions(const std::vector<ActionSpec>& actions) {
  if (!model_) throw LogicError("sim_tabletop: bind_actions before configure");
  const YAML::Node overrides = params_["action_overrides"];
  for (const auto& kv : overrides) {
    const std::string name = kv.first.as<std::string>();
    bool known = false;
    for (const auto& a : actions) known = known || a.name == name;
    if (!known)
      throw InputError(located(kv.first, where_), "sim_tabletop: action_overrides names '" + name +
                                                      "', not an action of the pipeline");
  }
  for (const auto& d : disturbances_) {
    bool known = d.during.empty();
    for (const auto& a : actions) known = known || a.name == d.during;
    if (!known)
      throw InputError(d.during_where, "sim_tabletop: disturbance during '" + d.during +
                                           "', not an action of the pipeline");
  }
  primitives_.clear();
  for (const auto& a : actions)
    primitives_.push_back(parse_primitive(a, overrides[a.name], *model_));
  last_status_.assign(primitives_.size(), Status::Idle);
  started_at_.assign(primitives_.size(), std::nan(""));
}

void SimTabletop::reset(std::uint64_t seed) {
  if (!scene_) throw LogicError("sim_tabletop: reset before configure");
  Rng rng(seed);
  scene_->reset(rng, randomize_start_, start_);
  noise_ = Rng(mix_seed(seed, 0x6f6273));  // the observation noise has its own stream
  active_.reset();
  active_index_ = -1;
  time_ = 0.0;
  std::fill(fired_.begin(), fired_.end(), 0);
  happened_.clear();
  std::fill(last_status_.begin(), last_status_.end(), Status::Idle);
  std::fill(started_at_.begin(), started_at_.end(), std::nan(""));
  rehearsing_ = false;
  fire_due_disturbances();  // after_s 0 without `during`: part of the start state
}

bool SimTabletop::reset_to(const PoseFrame& objects) {
  if (!scene_) throw LogicError("sim_tabletop: reset_to before configure");
  std::vector<StartOverride> at;
  for (std::size_t i = 0; i < objects.entities.size() && i < objects.poses.size(); ++i) {
    const int o = model_->index(objects.entities[i]);
    if (o < 0 || model_->objects()[o].fixture || !objects.poses[i].valid()) continue;
    StartOverride s;
    s.object = o;
    s.position = objects.poses[i].position + Eigen::Vector3d(0, 0, kRestLift);
    at.push_back(s);
  }
  Rng rng(0);
  scene_->reset(rng, false, at);
  noise_ = Rng(0);
  active_.reset();
  active_index_ = -1;
  time_ = 0.0;
  // A rehearsal replays the person's start: no scripted disturbance.
  std::fill(fired_.begin(), fired_.end(), 1);
  happened_.clear();
  std::fill(last_status_.begin(), last_status_.end(), Status::Idle);
  std::fill(started_at_.begin(), started_at_.end(), std::nan(""));
  rehearsing_ = true;
  return true;
}

PoseFrame SimTabletop::observe(const std::vector<std::string>& entities) const {
  PoseFrame frame;
  frame.entities = entities;
  frame.poses.resize(entities.size());
  for (std::size_t i = 0; i < entities.size(); ++i) {
    const std::string& name = entities[i];
    Pose& p = frame.poses[i];
    if (name == hand_.wrist) {
      p.position = scene_->wrist();
    } else if (name == hand_.thumb) {
      p.position = scene_->thumb();
    } else if (name == hand_.index) {
      p.position = scene_->index_finger();
    } else if (const int o = model_->index(name); o >= 0) {
      p = scene_->pose(o);
    } else {
      continue;  // not in this world: reported missing (NaN), never zero
    }
    if (observation_noise_ > 0 && !rehearsing_) p.position += noise_.normal3(observation_noise_);
  }
  return frame;
}

Status SimTabletop::start(int action) {
  if (action < 0 || action >= static_cast<int>(primitives_.size()))
    throw LogicError("sim_tabletop: start of unknown action index " + std::to_string(action));
  if (active_ && active_index_ != action) halt(active_index_);
  active_ = std::make_unique<RunningPrimitive>(primitives_[action], *scene_);
  active_index_ = action;
  started_at_[action] = time_;
  last_status_[action] = active_->status();
  if (active_->status() != Status::Running) active_.reset();
  return last_status_[action];
}

Status SimTabletop::start_following(int action, const Trajectory& trajectory) {
  if (action < 0 || action >= static_cast<int>(primitives_.size()))
    throw LogicError("sim_tabletop: start of unknown action index " + std::to_string(action));
  if (!trajectory.hand.empty() && trajectory.hand != hand_.wrist)
    throw InputError("sim_tabletop follows trajectories of the wrist landmark '" + hand_.wrist +
                     "', not of '" + trajectory.hand + "'");
  FollowedPath path = followed_path(trajectory, *model_);
  if (active_ && active_index_ != action) halt(active_index_);
  active_ = std::make_unique<RunningPrimitive>(primitives_[action], *scene_, std::move(path));
  active_index_ = action;
  started_at_[action] = time_;
  last_status_[action] = active_->status();
  return last_status_[action];
}

MotionLimits SimTabletop::motion_limits() const {
  const GripperConfig& g = model_->gripper();
  // The aperture is reported over a wider span than the gap moves.
  return MotionLimits{g.max_speed, g.max_acceleration,
                      g.finger_speed * g.reported_max_distance / (g.stroke + 2.0 * g.pad)};
}

Status SimTabletop::update(int action) {
  if (action < 0 || action >= static_cast<int>(primitives_.size()))
    throw LogicError("sim_tabletop: update of unknown action index " + std::to_string(action));
  return last_status_[action];
}

void SimTabletop::halt(int action) {
  if (active_ && active_index_ == action) {
    active_.reset();  // the gripper stays where it is
    active_index_ = -1;
  }
  if (action >= 0 && action < static_cast<int>(last_status_.size()))
    last_status_[action] = Status::Idle;
}

void SimTabletop::step(double dt) {
  if (active_) {
    last_status_[active_index_] = active_->advance(*scene_, dt);
    if (last_status_[active_index_] != Status::Running) {
      active_.reset();
      active_index_ = -1;
    }
  }
  scene_->step(dt);
  time_ += dt;
  fire_due_disturbances();
}

void SimTabletop::fire_due_disturbances() {
  for (std::size_t k = 0; k < disturbances_.size(); ++k) {
    if (fired_[k]) continue;
    const Disturbance& d = disturbances_[k];
    bool due = false;
    if (d.during.empty()) {
      due = time_ + 1e-9 >= d.after_s;
    } else if (active_) {
      const PrimitiveSpec& running = active_->spec();
      due = running.action == d.during && active_->elapsed() + 1e-9 >= d.after_s;
    }
    if (!due) continue;
    fired_[k] = 1;
    apply(d);
  }
}

void SimTabletop::apply(const Disturbance& d) {
  Scene& s = *scene_;
  const auto& objects = model_->objects();
  std::string what;  // for disturbances(); empty = it changed nothing
  switch (d.kind) {
    case Disturbance::Kind::TakeGrasped:
      if (s.held() >= 0) {
        what = "take_grasped " + objects[s.held()].name;
        s.take_held(d.to ? *d.to : s.start_position(s.held()));
      }
      break;
    case Disturbance::Kind::DropGrasped:
      if (s.held() >= 0) what = "drop_grasped " + objects[s.held()].name;
      s.drop_held();
      break;
    case Disturbance::Kind::Move:
      what = "move " + objects[d.entity].name;
      s.place(d.entity, d.to ? *d.to : s.start_position(d.entity));
      break;
    case Disturbance::Kind::PlaceOn:
      what = "place_on " + objects[d.entity].name + " " + objects[d.support].name;
      s.place_on(d.entity, d.support, d.drop_height);
      break;
  }
  if (!what.empty()) {
    char at[32];
    std::snprintf(at, sizeof at, " at %.2f s", time_);
    happened_.push_back(what + (d.during.empty() ? "" : " during " + d.during) + at);
  }
  // A disturbance at the start is part of the start state: let it settle.
  if (time_ == 0.0)
    for (int k = 0; k < 200 && s.any_falling(); ++k) s.step(1.0 / 60.0);
}

}  // namespace ilbert::tabletop
