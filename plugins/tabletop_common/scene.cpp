// Scene: kinematic gripper, held objects, objects falling onto FCL contact.
#include "tabletop_common/scene.hpp"

#include <algorithm>
#include <numeric>

namespace ilbert::tabletop {

Eigen::Vector3d read_vector3(const YAML::Node& node) {
  return {node[0].as<double>(), node[1].as<double>(), node[2].as<double>()};
}

std::shared_ptr<const SceneModel> SceneModel::from_world(const World& world) {
  auto model = std::make_shared<SceneModel>();
  model->file_ = world.file.string();
  // World::load filled every default of these sections (world.schema.json).
  if (auto it = world.sections.find("gripper"); it != world.sections.end()) {
    const YAML::Node& g = it->second;
    GripperConfig& c = model->gripper_;
    c.home = read_vector3(g["home"]);
    c.max_speed = g["max_speed"].as<double>();
    c.max_acceleration = g["max_acceleration"].as<double>();
    c.position_tolerance = g["position_tolerance"].as<double>();
    c.finger_axis = read_vector3(g["finger_axis"]).normalized();
    c.stroke = g["stroke"].as<double>();
    c.min_gap = g["min_gap"].as<double>();
    c.pad = g["pad"].as<double>();
    c.finger_speed = g["finger_speed"].as<double>();
    c.grip_compliance = g["grip_compliance"].as<double>();
    c.grasp_tolerance = g["grasp_tolerance"].as<double>();
    c.reported_max_distance = g["reported_max_distance"].as<double>();
    c.wrist_offset = read_vector3(g["wrist_offset"]);
    c.reopen_on_loss = g["reopen_on_loss"].as<bool>();
  }
  if (auto it = world.sections.find("physics"); it != world.sections.end()) {
    const YAML::Node& p = it->second;
    PhysicsConfig& c = model->physics_;
    c.gravity = p["gravity"].as<double>();
    c.fall_step = p["fall_step"].as<double>();
    c.contact_resolution = p["contact_resolution"].as<double>();
    c.floor = p["floor"].as<double>();
  }
  for (const auto& e : world.entities) {
    SceneObject o;
    o.name = e.name;
    o.fixture = e.fixture;
    o.initial = e.initial;
    o.randomize_lo = e.randomize_lo;
    o.randomize_hi = e.randomize_hi;
    o.where = e.where;
    if (e.shape) {
      o.shape.emplace(*e.shape);
      o.grasp_width = e.extra && e.extra["grasp_width"]
                          ? e.extra["grasp_width"].as<double>()
                          : o.shape->extent_along(e.initial, model->gripper_.finger_axis);
      if (!o.fixture && o.grasp_width > model->gripper_.stroke) o.grasp_width = 0.0;  // too wide
    }
    if (o.fixture) o.grasp_width = 0.0;
    model->objects_.push_back(std::move(o));
  }
  return model;
}

int SceneModel::index(const std::string& name) const {
  for (std::size_t i = 0; i < objects_.size(); ++i)
    if (objects_[i].name == name) return static_cast<int>(i);
  return -1;
}

Scene::Scene(std::shared_ptr<const SceneModel> model) : model_(std::move(model)) {
  const std::size_t n = model_->objects().size();
  poses_.resize(n);
  start_.resize(n);
  fall_speed_.assign(n, 0.0);
  falling_.assign(n, 0);
  obstacles_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) poses_[i] = model_->objects()[i].initial;
  tcp_ = model_->gripper().home;
  gap_ = model_->gripper().stroke;
}

void Scene::reset(Rng& rng, bool randomize, const std::vector<StartOverride>& overrides) {
  const auto& objects = model_->objects();
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const SceneObject& o = objects[i];
    Eigen::Vector3d position = o.initial.position;
    Eigen::Vector3d lo = o.randomize_lo, hi = o.randomize_hi;
    for (const auto& ov : overrides) {
      if (ov.object != static_cast<int>(i)) continue;
      if (ov.position) position = *ov.position;
      if (ov.randomize) std::tie(lo, hi) = *ov.randomize;
    }
    // Draw for every object, fixtures included, so adding a randomised
    // object does not shift the other objects' draws.
    const Eigen::Vector3d offset = rng.uniform3(lo, hi);
    if (randomize && !o.fixture) position += offset;
    poses_[i].position = position;
    poses_[i].orientation = o.initial.orientation;
    fall_speed_[i] = 0.0;
    falling_[i] = 0;
  }
  tcp_ = model_->gripper().home;
  gap_ = model_->gripper().stroke;
  held_ = -1;
  settle_all();
  for (std::size_t i = 0; i < objects.size(); ++i) start_[i] = poses_[i].position;
}

void Scene::settle_all() {
  const auto& objects = model_->objects();
  std::vector<int> order(objects.size());
  std::iota(order.begin(), order.end(), 0);
  // Lowest first, so a stack settles bottom-up.
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return poses_[a].position.z() < poses_[b].position.z(); });
  for (int i : order) {
    if (objects[i].fixture || !objects[i].shape || i == held_) continue;
    obstacles_.clear();
    for (std::size_t j = 0; j < objects.size(); ++j)
      if (static_cast<int>(j) != i && objects[j].shape)
        obstacles_.push_back({&*objects[j].shape, poses_[j]});
    const double room = poses_[i].position.z() - model_->physics().floor;
    poses_[i].position.z() -=
        drop_distance(*objects[i].shape, poses_[i], obstacles_, std::max(0.0, room),
                      model_->physics().fall_step, model_->physics().contact_resolution);
    falling_[i] = 0;
    fall_speed_[i] = 0.0;
  }
}

void Scene::wake_resting() {
  const auto& objects = model_->objects();
  for (std::size_t i = 0; i < objects.size(); ++i)
    if (!objects[i].fixture && objects[i].shape && static_cast<int>(i) != held_) falling_[i] = 1;
}

void Scene::place(int object, const Eigen::Vector3d& position) {
  if (object == held_) held_ = -1;
  poses_[object].position = position;
  fall_speed_[object] = 0.0;
  wake_resting();
}

void Scene::place_on(int object, int support, double drop_height) {
  const auto& objects = model_->objects();
  Eigen::Vector3d position = poses_[object].position;
  if (objects[support].shape && objects[object].shape) {
    const Eigen::AlignedBox3d below = objects[support].shape->bounds(poses_[support]);
    const Eigen::AlignedBox3d self = objects[object].shape->bounds(poses_[object]);
    position.head<2>() += below.center().head<2>() - self.center().head<2>();
    position.z() += below.max().z() - self.min().z() + drop_height;
  } else {
    position = poses_[support].position + Eigen::Vector3d(0, 0, drop_height);
  }
  place(object, position);
}

void Scene::set_tcp(const Eigen::Vector3d& tcp) {
  tcp_ = tcp;
  if (held_ >= 0) poses_[held_].position = tcp_ + held_offset_;
}

void Scene::set_gap(double gap) {
  const GripperConfig& g = model_->gripper();
  gap = std::clamp(gap, g.min_gap, g.stroke);
  if (held_ >= 0) {
    const double width = model_->objects()[held_].grasp_width;
    if (gap > width + 2.0 * g.grip_compliance) {
      drop_held();  // opened past the pads' reach: it slips out and falls
    } else {
      gap = std::max(gap, width);
    }
  }
  gap_ = gap;
}

bool Scene::between_fingers(int object) const {
  const SceneObject& o = model_->objects()[object];
  if (!o.shape) return false;
  Eigen::AlignedBox3d box = o.shape->bounds(poses_[object]);
  const double grow = model_->gripper().grasp_tolerance;
  box.min().array() -= grow;
  box.max().array() += grow;
  return box.contains(tcp_);
}

bool Scene::try_hold(int object) {
  if (held_ == object) return true;
  if (held_ >= 0) return false;
  const SceneObject& o = model_->objects()[object];
  if (o.fixture || o.grasp_width <= 0.0 || !between_fingers(object)) return false;
  const double reach = 2.0 * model_->gripper().grip_compliance;
  if (gap_ > o.grasp_width + reach || gap_ < o.grasp_width - reach) return false;
  held_ = object;
  held_offset_ = poses_[object].position - tcp_;
  falling_[object] = 0;
  fall_speed_[object] = 0.0;
  gap_ = std::max(gap_, o.grasp_width);
  wake_resting();  // whatever stood on it
  return true;
}

void Scene::drop_held() {
  if (held_ < 0) return;
  const int object = held_;
  held_ = -1;
  fall_speed_[object] = 0.0;
  wake_resting();
}

void Scene::take_held(const Eigen::Vector3d& position) {
  if (held_ < 0) return;
  place(held_, position);
  if (model_->gripper().reopen_on_loss) gap_ = model_->gripper().stroke;
}

double Scene::reported_finger_distance() const {
  const GripperConfig& g = model_->gripper();
  return (gap_ + 2.0 * g.pad) * g.reported_max_distance / (g.stroke + 2.0 * g.pad);
}

Eigen::Vector3d Scene::thumb() const {
  return tcp_ + model_->gripper().finger_axis * (reported_finger_distance() / 2.0);
}

Eigen::Vector3d Scene::index_finger() const {
  return tcp_ - model_->gripper().finger_axis * (reported_finger_distance() / 2.0);
}

bool Scene::any_falling() const {
  return std::any_of(falling_.begin(), falling_.end(), [](char f) { return f != 0; });
}

void Scene::step(double dt) {
  for (std::size_t i = 0; i < falling_.size(); ++i)
    if (falling_[i]) fall(static_cast<int>(i), dt);
}

void Scene::fall(int object, double dt) {
  const auto& objects = model_->objects();
  const PhysicsConfig& physics = model_->physics();
  fall_speed_[object] += physics.gravity * dt;
  const double wanted = fall_speed_[object] * dt;
  obstacles_.clear();
  for (std::size_t j = 0; j < objects.size(); ++j)
    if (static_cast<int>(j) != object && objects[j].shape)
      obstacles_.push_back({&*objects[j].shape, poses_[j]});
  const double room = std::max(0.0, poses_[object].position.z() - physics.floor);
  const double allowed = std::min(wanted, room);
  const double moved = drop_distance(*objects[object].shape, poses_[object], obstacles_, allowed,
                                     physics.fall_step, physics.contact_resolution);
  poses_[object].position.z() -= moved;
  if (moved < wanted) {  // landed (or reached the floor)
    falling_[object] = 0;
    fall_speed_[object] = 0.0;
  }
}

}  // namespace ilbert::tabletop
