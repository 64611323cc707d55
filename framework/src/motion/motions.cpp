// Learned motions between the demonstrations, the motion learner plugins and
// the backend (motions.hpp).
#include "ilbert/motions.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <set>

namespace ilbert {

namespace {

// Fills the NaN entries of `v` linearly between tracked ones (held at the
// ends). False if fewer than 2 are tracked.
bool fill_gaps(Eigen::VectorXd& v) {
  std::vector<long> known;
  for (long k = 0; k < v.size(); ++k)
    if (std::isfinite(v[k])) known.push_back(k);
  if (known.size() < 2) return false;
  for (long k = 0; k < known.front(); ++k) v[k] = v[known.front()];
  for (long k = known.back() + 1; k < v.size(); ++k) v[k] = v[known.back()];
  for (std::size_t j = 0; j + 1 < known.size(); ++j) {
    const long a = known[j], b = known[j + 1];
    for (long k = a + 1; k < b; ++k) v[k] = v[a] + (v[b] - v[a]) * (k - a) / double(b - a);
  }
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Positions of entity `e` over frames [first, last] of `track`, one row per
// frame: NaN where the tracker lost it, and where one frame is further than
// kJump from the per-axis median of the tracked frames within kHalf of it (a
// tracking outlier: a landmark seen centimetres off for a frame or two). The
// median of a smooth motion is its middle frame, even a fast one; a sharp
// turn of 10 m/s^2 departs from it by under 6 mm at 30 frames per second.
// One such frame made a held block look loose (its offset from the wrist
// jumped 12 cm), so the carry was planned as the hand's.
Eigen::Matrix<double, Eigen::Dynamic, 3> tracked_positions(const PoseTrack& track, int e, int first,
                                                           int last) {
  constexpr int kHalf = 2;        // frames either side
  constexpr double kJump = 0.02;  // metres: beyond jitter, within any real jump
  const long n = last - first + 1;
  Eigen::Matrix<double, Eigen::Dynamic, 3> seen(n, 3);
  for (long k = 0; k < n; ++k) {
    const Pose p = track.pose(first + static_cast<int>(k), e);
    seen.row(k) = p.valid() ? Eigen::RowVector3d(p.position.transpose())
                            : Eigen::RowVector3d::Constant(std::nan(""));
  }
  Eigen::Matrix<double, Eigen::Dynamic, 3> out = seen;
  std::vector<double> window;
  for (long k = 0; k < n; ++k) {
    if (!seen.row(k).allFinite()) continue;
    Eigen::RowVector3d mid;
    bool enough = true;
    for (int d = 0; d < 3 && enough; ++d) {
      window.clear();
      for (long j = std::max(0L, k - kHalf); j <= std::min(n - 1, k + kHalf); ++j)
        if (std::isfinite(seen(j, d))) window.push_back(seen(j, d));
      enough = window.size() >= 3;
      if (enough) mid[d] = median(window);
    }
    if (enough && (seen.row(k) - mid).norm() > kJump) out.row(k).setConstant(std::nan(""));
  }
  return out;
}

// The entity `held` (LearnedMotion::held) names for `action`, or -1.
int held_entity(const Pipeline& pipeline, const ActionSpec& action, const std::string& held) {
  if (held.empty()) return -1;
  if (held.size() > 2 && held.front() == '{' && held.back() == '}') {
    const std::string role = held.substr(1, held.size() - 2);
    for (const auto& [r, e] : action.binding)
      if (r == role) return pipeline.entity_index(e);
    return -1;
  }
  return pipeline.entity_index(held);
}

// The entity the hand carries over frames [first, last] of `track`, or -1
// (carried_entity's rule).
int carried_in(const Pipeline& pipeline, const PoseTrack& track, int first, int last, int hand,
               int frame) {
  constexpr double kMinTravel = 0.02;  // metres: beyond any tracking jitter
  int best = -1;
  double best_travel = kMinTravel;
  const auto h = tracked_positions(track, hand, first, last);
  for (int e = 0; e < static_cast<int>(pipeline.entities.size()); ++e) {
    if (pipeline.entities[static_cast<std::size_t>(e)].hand || e == frame) continue;
    const auto o = tracked_positions(track, e, first, last);
    std::vector<Eigen::Vector3d> offsets, at;
    for (long k = 0; k < o.rows(); ++k) {
      if (!o.row(k).allFinite() || !h.row(k).allFinite()) continue;
      offsets.push_back((o.row(k) - h.row(k)).transpose());
      at.push_back(o.row(k).transpose());
    }
    if (offsets.size() < 2) continue;
    const double travel = (at.back() - at.front()).norm();
    double spread = 0.0;
    for (const auto& x : offsets) spread = std::max(spread, (x - offsets.front()).norm());
    if (travel > best_travel && spread < travel / 4.0) {
      best = e;
      best_travel = travel;
    }
  }
  return best;
}

// How LearnedMotion::held and ::follows name entity `e` for `action`: a
// skill's binding names its role (the role is what the bindings share).
std::string entity_label(const Pipeline& pipeline, const ActionSpec& action, int e) {
  std::string label = pipeline.entities[static_cast<std::size_t>(e)].name;
  for (const auto& [role, entity] : action.binding)
    if (entity == label) label = "{" + role + "}";
  return label;
}

}  // namespace

namespace {

constexpr int kSkip = -2;  // entity_of: this segment says nothing

// The one label (entity_label) that `entity_of(demo, segment, action)` gives
// every segment of `demos` showing motion key `key`, or empty if it gives -1
// for one of them, or not the same for all; a segment it gives kSkip for is
// left out.
template <typename EntityOf>
std::string one_entity(const Pipeline& pipeline, const std::vector<Demonstration>& demos,
                       const std::string& key, EntityOf entity_of) {
  std::string out;
  bool any = false;
  for (const auto& demo : demos) {
    for (const auto& seg : demo.segments) {
      const int a = pipeline.action_index(seg.action);
      if (a < 0) continue;
      const ActionSpec& action = pipeline.actions[static_cast<std::size_t>(a)];
      if (action.motion.empty() || action.motion_key() != key) continue;
      const int e = entity_of(demo, seg, action);
      if (e == kSkip) continue;
      if (e < 0) return "";
      const std::string label = entity_label(pipeline, action, e);
      if (any && label != out) return "";
      out = label;
      any = true;
    }
  }
  return out;
}

}  // namespace

std::string carried_entity(const Pipeline& pipeline, const std::vector<Demonstration>& demos,
                           const std::string& key) {
  const int hand = pipeline.motion_hand();
  if (hand < 0) return "";
  return one_entity(pipeline, demos, key,
                    [&](const Demonstration& demo, const Segment& seg, const ActionSpec& action) {
                      const int first = std::max(0, seg.first);
                      const int last = std::min(demo.track.frames() - 1, seg.last);
                      if (last - first < 1) return kSkip;
                      const int frame = action.motion_frame.empty()
                                            ? -1
                                            : pipeline.entity_index(action.motion_frame);
                      return carried_in(pipeline, demo.track, first, last, hand, frame);
                    });
}

std::string released_entity(const Pipeline& pipeline, const std::vector<Demonstration>& demos,
                            const std::string& key) {
  const int hand = pipeline.motion_hand();
  if (hand < 0) return "";
  return one_entity(pipeline, demos, key,
                    [&](const Demonstration& demo, const Segment& seg, const ActionSpec& action) {
                      if (!action.motion_frame.empty()) return -1;
                      // The segment that starts last before this one: what the hand held
                      // when this one began.
                      const Segment* before = nullptr;
                      for (const auto& s : demo.segments)
                        if (s.first < seg.first && (!before || s.first > before->first))
                          before = &s;
                      if (!before) return -1;
                      const int first = std::max(0, before->first);
                      const int last = std::min(demo.track.frames() - 1, before->last);
                      if (last - first < 1) return -1;
                      return carried_in(pipeline, demo.track, first, last, hand, -1);
                    });
}

std::vector<MotionSample> motion_samples(const Pipeline& pipeline, const Demonstration& demo,
                                         const std::string& key, const std::string& held) {
  std::vector<MotionSample> out;
  const int hand = pipeline.motion_hand();
  const auto [thumb, index] = pipeline.motion_fingers();
  const PoseTrack& track = demo.track;
  if (hand < 0 || track.frames() == 0) return out;
  for (const auto& seg : demo.segments) {
    const int a = pipeline.action_index(seg.action);
    if (a < 0) continue;
    const ActionSpec& action = pipeline.actions[static_cast<std::size_t>(a)];
    if (action.motion.empty() || action.motion_key() != key) continue;
    const int first = std::max(0, seg.first), last = std::min(track.frames() - 1, seg.last);
    const long n = last - first + 1;
    if (n < 2) continue;
    int moved = hand;
    if (!held.empty()) {
      moved = held_entity(pipeline, action, held);
      if (moved < 0) continue;
    }
    Eigen::Matrix<double, Eigen::Dynamic, 4> pts(n, 4);
    const auto at = tracked_positions(track, moved, first, last);
    bool tracked = true;
    for (int d = 0; d < 3 && tracked; ++d) {
      Eigen::VectorXd col = at.col(d);
      tracked = fill_gaps(col);
      pts.col(d) = col;
    }
    if (!tracked) continue;
    // The frame: the target's median position over the segment (tracking
    // jitter of a target at rest cancels); without a target, where the hand
    // started.
    Eigen::Vector3d origin = pts.row(0).head<3>().transpose();
    const int frame = action.motion_frame.empty() ? -1 : pipeline.entity_index(action.motion_frame);
    if (frame >= 0) {
      for (int d = 0; d < 3; ++d) {
        std::vector<double> values;
        for (int f = first; f <= last; ++f) {
          const double x = track.pose(f, frame).position[d];
          if (std::isfinite(x)) values.push_back(x);
        }
        origin[d] = median(std::move(values));
      }
      if (!origin.allFinite()) continue;
    }
    for (int d = 0; d < 3; ++d) pts.col(d).array() -= origin[d];
    Eigen::VectorXd aperture = Eigen::VectorXd::Constant(n, std::nan(""));
    if (thumb >= 0 && index >= 0) {
      const auto p = tracked_positions(track, thumb, first, last);
      const auto q = tracked_positions(track, index, first, last);
      for (long k = 0; k < n; ++k)
        if (p.row(k).allFinite() && q.row(k).allFinite())
          aperture[k] = (p.row(k) - q.row(k)).norm();
      if (!fill_gaps(aperture)) aperture.setConstant(std::nan(""));
    }
    pts.col(3) = aperture;
    out.push_back(MotionSample{demo.id, track.fps, std::move(pts)});
  }
  return out;
}

std::vector<LearnedMotion> learn_motions(const Pipeline& pipeline,
                                         const std::vector<Demonstration>& demos,
                                         const MotionLearners& learners,
                                         const std::vector<LearnedMotion>& previous) {
  std::vector<LearnedMotion> out = previous;
  std::set<std::string> done;
  for (const auto& action : pipeline.actions) {
    if (action.motion.empty() || !done.insert(action.motion_key()).second) continue;
    const std::string& key = action.motion_key();
    auto it =
        std::find_if(out.begin(), out.end(), [&](const LearnedMotion& m) { return m.name == key; });
    const auto learner = learners.find(action.motion);
    // A key learned by another plugin before starts over with this one; one
    // learned on keeps whose motion it is.
    const bool on = it != out.end() && it->plugin == action.motion;
    const std::string held = on ? it->held : carried_entity(pipeline, demos, key);
    const std::string follows = on             ? it->follows
                                : held.empty() ? released_entity(pipeline, demos, key)
                                               : "";
    std::vector<MotionSample> samples;
    for (const auto& d : demos)
      for (auto& s : motion_samples(pipeline, d, key, held)) samples.push_back(std::move(s));
    if (samples.empty()) {
      if (it == out.end())
        spdlog::info(
            "no demonstration shows {} with a tracked hand: it keeps its primitive's motion", key);
      continue;
    }
    if (learner == learners.end() || !learner->second)
      throw LogicError("learn_motions: no motion learner '" + action.motion + "' given");
    LearnedMotion m;
    m.name = key;
    m.plugin = action.motion;
    m.held = held;
    m.follows = follows;
    m.segments = static_cast<int>(samples.size()) + (on ? it->segments : 0);
    m.params = learner->second->learn(samples, on ? it->params : YAML::Node());
    if (it != out.end())
      *it = std::move(m);
    else
      out.push_back(std::move(m));
  }
  return out;
}

const LearnedMotion* find_motion(const std::vector<LearnedMotion>& motions,
                                 const ActionSpec& action) {
  if (action.motion.empty()) return nullptr;
  for (const auto& m : motions)
    if (m.name == action.motion_key()) return &m;
  return nullptr;
}

Trajectory plan_motion(const Pipeline& pipeline, const ActionSpec& action,
                       const LearnedMotion& motion, const MotionLearner& learner,
                       const Backend& backend) {
  const int hand = pipeline.motion_hand();
  const auto [thumb, index] = pipeline.motion_fingers();
  if (hand < 0) throw LogicError("plan_motion: the pipeline has no hand landmark");
  std::vector<std::string> names{pipeline.entities[hand].name};
  if (thumb >= 0) {
    names.push_back(pipeline.entities[thumb].name);
    names.push_back(pipeline.entities[index].name);
  }
  if (!action.motion_frame.empty()) names.push_back(action.motion_frame);
  const int held = held_entity(pipeline, action, motion.held);
  if (!motion.held.empty() && held < 0)
    throw LogicError("plan_motion: " + action.name + " binds no entity to " + motion.held);
  if (held >= 0) names.push_back(pipeline.entities[static_cast<std::size_t>(held)].name);
  // What it lets go, when it has no frame of its own (a release).
  const bool lets_go = !motion.follows.empty() && action.motion_frame.empty() && held < 0;
  const int follows = lets_go ? held_entity(pipeline, action, motion.follows) : -1;
  if (lets_go && follows < 0)
    throw LogicError("plan_motion: " + action.name + " binds no entity to " + motion.follows);
  if (follows >= 0) names.push_back(pipeline.entities[static_cast<std::size_t>(follows)].name);
  const PoseFrame now = backend.observe(names);
  if (now.poses.size() != names.size())
    throw ExecutionFault(ExecutionFault::Kind::Backend,
                         "the backend reported " + std::to_string(now.poses.size()) +
                             " poses for " + std::to_string(names.size()) + " entities");
  const Pose& h = now.poses.front();
  const std::size_t at_frame = held >= 0 ? names.size() - 2 : names.size() - 1;
  const Pose* frame = action.motion_frame.empty() ? nullptr : &now.poses[at_frame];
  const Pose& moved = held >= 0 ? now.poses.back() : h;
  const Pose* released = follows >= 0 ? &now.poses.back() : nullptr;
  for (std::size_t k = 0; k < names.size(); ++k)
    if (!now.poses[k].valid() && (k == 0 || (frame && k == at_frame) || &now.poses[k] == &moved ||
                                  &now.poses[k] == released))
      throw ExecutionFault(ExecutionFault::Kind::Backend,
                           "action " + action.name + " follows a learned motion, and the " +
                               "backend reports no pose of " + names[k]);
  const Eigen::Vector3d origin = frame ? frame->position : moved.position;
  Eigen::Vector4d start;
  start.head<3>() = moved.position - origin;
  start[3] = thumb >= 0 && now.poses[1].valid() && now.poses[2].valid()
                 ? (now.poses[1].position - now.poses[2].position).norm()
                 : std::nan("");
  Trajectory t;
  t.action = action.name;
  t.motion = motion.name;
  t.frame = action.motion_frame;
  t.hand = names.front();
  t.points = learner.plan(motion.params, start, backend.motion_limits());
  // Without a frame entity the motion is relative to where it started: in
  // world coordinates from here. A carried object's motion becomes the
  // hand's at the offset the robot holds it at (its own grasp, not a
  // person's).
  const Eigen::Vector3d shift =
      (frame ? Eigen::Vector3d::Zero() : origin) + (h.position - moved.position);
  for (auto& w : t.points) w.position += shift;
  // A release's path, relative to where the hand started, moves with what
  // it lets go once that lies on its own (the backend tracks a frame entity
  // it does not hold): the hand ends where the people's did relative to the
  // object, not relative to a drop the people never made (the gripper let
  // go higher than a hand that set the block down, the block fell further,
  // and the hand's distance to it passed the people's by the difference).
  if (released) {
    for (auto& w : t.points) w.position -= released->position;
    t.frame = names.back();
  }
  return t;
}

Status start_action(Backend& backend, int b, const Pipeline& pipeline,
                    const std::vector<LearnedMotion>& motions, const MotionLearners& learners,
                    Trajectory* planned) {
  const ActionSpec& action = pipeline.actions.at(static_cast<std::size_t>(b));
  if (planned) *planned = Trajectory{action.name, "", "", "", {}};
  const LearnedMotion* m = find_motion(motions, action);
  if (!m) return backend.start(b);
  const auto learner = learners.find(m->plugin);
  if (learner == learners.end() || !learner->second)
    throw LogicError("start_action: the motion learner '" + m->plugin + "' of " + m->name +
                     " is not loaded (Session::attach_motions)");
  if (!backend.can_follow()) {
    static std::mutex mutex;
    static std::set<std::string> said;
    std::lock_guard lock(mutex);
    if (said.insert(action.name).second)
      spdlog::warn(
          "the backend cannot follow a trajectory: {} runs its primitive, not its learned "
          "motion",
          action.name);
    return backend.start(b);
  }
  const Trajectory t = plan_motion(pipeline, action, *m, *learner->second, backend);
  spdlog::info("{} follows its learned motion: {} waypoints over {:.2f} s", action.name,
               t.points.size(), t.duration());
  const Status s = backend.start_following(b, t);
  if (planned) *planned = t;
  return s;
}

}  // namespace ilbert
