#include "scene_view.hpp"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace ilbert::web {

namespace {

RenderSettings picture_settings() {
  // A picture for a person, not a sensor: no noise, no blur, plain surfaces.
  RenderSettings s;
  s.color_noise = 0;
  s.depth_noise = 0;
  s.motion_blur = false;
  s.clutter_cell = 0;
  return s;
}

// The gripper as the camera sees it: a block at the wrist, a pad at each
// finger. The world gives the hand no shape (a person's hand in the
// demonstrations, the robot's gripper at run time), so the picture does.
std::vector<ScenePart> hand_parts(const World& world, const Pipeline& pipeline) {
  std::vector<ScenePart> parts;
  for (const auto& e : pipeline.entities) {
    if (!e.hand) continue;
    if (const WorldEntity* w = world.find(e.name); w && w->shape) continue;
    ScenePart p;
    p.entity = e.name;
    const bool wrist = e.name.find("wrist") != std::string::npos || e.name == "hand";
    p.half = wrist ? Eigen::Vector3d(0.02, 0.03, 0.015) : Eigen::Vector3d(0.008, 0.008, 0.02);
    p.colour = wrist ? cv::Vec3f(60, 60, 190) : cv::Vec3f(40, 40, 150);  // BGR: red
    parts.push_back(p);
  }
  return parts;
}

// Top of an entity's shape in its frame (where its label points), or its origin.
Eigen::Vector3d top_of(const WorldEntity* e) {
  if (!e || !e->shape) return Eigen::Vector3d::Zero();
  const Shape& s = *e->shape;
  double half = 0;
  if (s.kind == Shape::Kind::Box) half = s.size.z() / 2;
  if (s.kind == Shape::Kind::Cylinder) half = s.height / 2;
  if (s.kind == Shape::Kind::Sphere) half = s.radius;
  return s.offset + Eigen::Vector3d(0, 0, half);
}

// "the lid" -> "lid": a label names the thing.
std::string label_text(const std::string& words) {
  std::string s = words.rfind("the ", 0) == 0 ? words.substr(4) : words;
  // The picture's font has ASCII only.
  for (char& c : s)
    if (static_cast<unsigned char>(c) >= 0x80) c = '?';
  return s;
}

// The planned path of the hand: an orange line through the waypoints (in
// the target's frame, placed where the target is now, as the backend
// follows it), a ring where it ends, and its action named in a corner.
void draw_motion(cv::Mat& color, const PinholeCamera& camera, const Trajectory& motion,
                 const std::vector<EntityState>& states, const Words& words) {
  if (motion.points.size() < 2) return;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  if (!motion.frame.empty()) {
    const auto it = std::find_if(states.begin(), states.end(),
                                 [&](const EntityState& s) { return s.name == motion.frame; });
    if (it == states.end() || !it->visible) return;  // the path is where its target is
    origin = it->position;
  }
  const cv::Scalar orange(0, 140, 255);  // BGR
  std::vector<cv::Point> line;
  for (const auto& w : motion.points) {
    const Eigen::Vector3d pc = camera.to_camera(origin + w.position);
    if (pc.z() < 0.05) continue;
    const Eigen::Vector2d px = camera.project_camera(pc);
    line.emplace_back(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y())));
  }
  if (line.size() < 2) return;
  cv::polylines(color, line, false, orange, 2, cv::LINE_AA);
  cv::circle(color, line.back(), 5, orange, 2, cv::LINE_AA);
  const std::string text = label_text("path: " + words.action(motion.action));
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  int base = 0;
  const cv::Size size = cv::getTextSize(text, font, 0.42, 1, &base);
  const cv::Rect tag(4, color.rows - size.height - base - 8, size.width + 6,
                     size.height + base + 4);
  cv::rectangle(color, tag, cv::Scalar(250, 250, 250), cv::FILLED);
  cv::rectangle(color, tag, orange, 1);
  cv::putText(color, text, cv::Point(tag.x + 3, tag.y + size.height + 2), font, 0.42,
              cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
}

}  // namespace

SceneView::SceneView(const World& world, const Pipeline& pipeline, const Words& words)
    : world_(world), words_(words), entities_(pipeline.entity_names()) {
  for (const auto& e : pipeline.entities)
    if (e.hand) hand_.push_back(e.name);
  // The hand is labelled once: at its wrist, or else its first landmark.
  for (const auto& h : hand_)
    if (hand_label_.empty() || h.find("wrist") != std::string::npos) hand_label_ = h;
  views_.push_back({SceneRenderer(world, overview_camera(world, 480, 360, 50.0), picture_settings(),
                                  hand_parts(world, pipeline)),
                    {},
                    false});
  views_.push_back({SceneRenderer(world, overview_camera(world, 480, 200, 12.0), picture_settings(),
                                  hand_parts(world, pipeline)),
                    {},
                    false});
}

void SceneView::update(long tick, const PoseFrame& frame) {
  std::vector<EntityState> states;
  for (std::size_t i = 0; i < frame.poses.size() && i < frame.entities.size(); ++i) {
    EntityState s;
    s.name = frame.entities[i];
    s.position = frame.poses[i].position;
    s.orientation = frame.poses[i].orientation;
    s.visible = frame.poses[i].valid();
    states.push_back(std::move(s));
  }
  std::lock_guard lock(state_mu_);
  states_ = std::move(states);
  tick_ = tick;
  ++version_;
}

void SceneView::set_motion(const Trajectory& motion) {
  std::lock_guard lock(state_mu_);
  if (motion.points.empty() && motion_.points.empty()) return;  // nothing drawn either way
  motion_ = motion;
  ++version_;
}

std::vector<SceneView::Label> SceneView::labels(const std::vector<EntityState>& states) const {
  auto where = [&](const std::string& name, Eigen::Vector3d& anchor) {
    const WorldEntity* w = world_.find(name);
    Pose pose = w ? w->initial : Pose{};
    for (const auto& s : states)
      if (s.name == name) {
        if (!s.visible) return false;
        pose.position = s.position;
        pose.orientation = s.orientation;
      }
    if (!pose.valid()) return false;
    anchor = pose.position + pose.orientation.normalized() * top_of(w);
    return true;
  };
  std::vector<Label> out;
  // The pipeline's objects, and the hand once (at its wrist, or its first landmark).
  for (const auto& name : entities_) {
    const bool hand = std::find(hand_.begin(), hand_.end(), name) != hand_.end();
    if (hand && name != hand_label_) continue;
    Label l{name, label_text(hand ? words_.entity("hand") : words_.entity(name)), {}};
    if (where(name, l.anchor)) out.push_back(l);
  }
  // Then the world's other things a person would name (a mat, a shelf), but
  // not the table under everything nor a part inside another (a bin's floor).
  const Eigen::AlignedBox3d extent = scene_extent(world_, 0);
  const double area = extent.sizes().x() * extent.sizes().y();
  std::vector<Eigen::Vector3d> placed;
  for (const auto& e : world_.entities) {
    if (!e.shape || !e.initial.valid()) continue;
    if (std::find(entities_.begin(), entities_.end(), e.name) != entities_.end()) {
      placed.push_back(e.initial.position);
      continue;
    }
    const Shape& s = *e.shape;
    const double footprint =
        s.kind == Shape::Kind::Box ? s.size.x() * s.size.y() : 4 * s.radius * s.radius;
    if (footprint > 0.25 * area) continue;
    const bool inside = std::any_of(placed.begin(), placed.end(), [&](const Eigen::Vector3d& p) {
      return (p - e.initial.position).head<2>().norm() < 0.04;
    });
    placed.push_back(e.initial.position);
    if (inside) continue;
    Label l{e.name, label_text(words_.entity(e.name)), {}};
    if (where(e.name, l.anchor)) out.push_back(l);
  }
  return out;
}

SceneView::Picture SceneView::picture(View which) {
  std::vector<EntityState> states;
  Trajectory motion;
  long tick, version;
  {
    std::lock_guard lock(state_mu_);
    states = states_;
    motion = motion_;
    tick = tick_;
    version = version_;
  }
  std::lock_guard lock(picture_mu_);
  Drawn& view = views_[static_cast<int>(which)];
  if (view.valid && view.cached.version == version) return view.cached;
  cv::Mat color, depth;
  cv::RNG rng(1);  // no noise: the generator is not read
  view.renderer.render(states, rng, color, depth);
  const PinholeCamera camera(view.renderer.camera());
  draw_motion(color, camera, motion, states, words_);
  // Labels: a dot on the thing, its name on a white tag beside it, tags
  // moved down where they would overlap (the lid on the can).
  std::vector<cv::Rect> tags;
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double scale = 0.42;
  for (const auto& l : labels(states)) {
    const Eigen::Vector3d pc = camera.to_camera(l.anchor);
    if (pc.z() < 0.05) continue;
    const Eigen::Vector2d px = camera.project_camera(pc);
    const cv::Point at(static_cast<int>(std::lround(px.x())),
                       static_cast<int>(std::lround(px.y())));
    int base = 0;
    const cv::Size size = cv::getTextSize(l.text, font, scale, 1, &base);
    cv::Rect tag(at.x + 6, at.y - size.height - 10, size.width + 6, size.height + base + 4);
    tag.x = std::clamp(tag.x, 0, std::max(0, color.cols - tag.width));
    for (int tries = 0; tries < 8; ++tries) {
      const bool overlaps = std::any_of(tags.begin(), tags.end(),
                                        [&](const cv::Rect& r) { return (r & tag).area() > 0; });
      if (!overlaps) break;
      tag.y += tag.height + 1;
    }
    tag.y = std::clamp(tag.y, 0, std::max(0, color.rows - tag.height));
    tags.push_back(tag);
    cv::circle(color, at, 3, cv::Scalar(20, 20, 20), cv::FILLED, cv::LINE_AA);
    cv::line(color, at, cv::Point(tag.x, tag.y + tag.height / 2), cv::Scalar(20, 20, 20), 1,
             cv::LINE_AA);
    cv::rectangle(color, tag, cv::Scalar(250, 250, 250), cv::FILLED);
    cv::rectangle(color, tag, cv::Scalar(90, 90, 90), 1);
    cv::putText(color, l.text, cv::Point(tag.x + 3, tag.y + size.height + 2), font, scale,
                cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
  }
  std::vector<uchar> png;
  // Fast compression: the picture is made for one look, many times a second.
  cv::imencode(".png", color, png, {cv::IMWRITE_PNG_COMPRESSION, 1});
  view.cached = Picture{std::string(png.begin(), png.end()), tick, version};
  view.valid = true;
  return view.cached;
}

}  // namespace ilbert::web
