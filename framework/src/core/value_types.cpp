// Small helpers of the core value types.
#include <algorithm>

#include "ilbert/action_model.hpp"
#include "ilbert/feature_series.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/range.hpp"
#include "ilbert/segment.hpp"
#include "ilbert/status.hpp"

namespace ilbert {

const Condition* find_condition(const ConditionSet& set, int feature) {
  for (const auto& c : set)
    if (c.feature == feature) return &c;
  return nullptr;
}

Condition* find_condition(ConditionSet& set, int feature) {
  for (auto& c : set)
    if (c.feature == feature) return &c;
  return nullptr;
}

bool holds(const ConditionSet& set, const double* values) {
  return std::all_of(set.begin(), set.end(),
                     [&](const Condition& c) { return c.range.contains(values[c.feature]); });
}

int PoseTrack::entity_index(const std::string& name) const {
  auto it = std::find(entities.begin(), entities.end(), name);
  return it == entities.end() ? -1 : static_cast<int>(it - entities.begin());
}

Pose PoseTrack::pose(int frame, int entity) const {
  Pose p;
  const auto row = data.row(frame);
  const int c = 7 * entity;
  p.position = Eigen::Vector3d(row(c), row(c + 1), row(c + 2));
  p.orientation = Eigen::Quaterniond(row(c + 6), row(c + 3), row(c + 4), row(c + 5));
  return p;
}

void PoseTrack::set_pose(int frame, int entity, const Pose& p) {
  const int c = 7 * entity;
  data.block<1, 3>(frame, c) = p.position.transpose();
  data(frame, c + 3) = p.orientation.x();
  data(frame, c + 4) = p.orientation.y();
  data(frame, c + 5) = p.orientation.z();
  data(frame, c + 6) = p.orientation.w();
}

PoseTrack PoseTrack::missing(std::vector<std::string> entities, int frames, double fps) {
  PoseTrack t;
  t.fps = fps;
  t.entities = std::move(entities);
  t.data = Eigen::MatrixXd::Constant(frames, 7 * static_cast<int>(t.entities.size()), std::nan(""));
  for (int e = 0; e < static_cast<int>(t.entities.size()); ++e) {
    t.data.block(0, 7 * e + 3, frames, 3).setZero();
    t.data.col(7 * e + 6).setOnes();
  }
  return t;
}

int FeatureSeries::index(const std::string& name) const {
  auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

std::vector<std::string> action_sequence(const Segmentation& segments) {
  std::vector<std::string> seq;
  for (const auto& s : segments)
    if (seq.empty() || seq.back() != s.action) seq.push_back(s.action);
  return seq;
}

double default_timeout(const ActionModel& action) {
  if (!(action.demonstrated_s > 0)) return 0.0;
  return std::max(10.0, 3.0 * action.demonstrated_s);
}

Range guard_range(const ActionModel& action, const Condition& pre) {
  const Condition* post = find_condition(action.post, pre.feature);
  if (!post) return pre.range;
  Range g = hull(pre.range, post->range);
  // Past the post range, on the far side from the pre range, by Alg. 3's
  // margin epsilon |v| (its default 0.1) or the post range's width where
  // that is less: an overshoot of the action's effect is no sign that the
  // action does not apply (a released block falls from the gripper's
  // opening further than from a person's hand; the hand's distance to it
  // passed the people's by a millimetre and the release was halted).
  constexpr double kEpsilon = 0.1;
  const Range& q = post->range;
  const double towards = (q.lo + q.hi) - (pre.range.lo + pre.range.hi);
  if (towards > 0 && q.hi > pre.range.hi)
    g.hi = q.hi + std::min(q.width(), kEpsilon * std::abs(q.hi));
  // Never below 0 from ranges that hold no negative value (a distance).
  if (towards < 0 && q.lo < pre.range.lo) {
    g.lo = q.lo - std::min(q.width(), kEpsilon * std::abs(q.lo));
    if (q.lo >= 0) g.lo = std::max(0.0, g.lo);
  }
  return g;
}

int TaskModel::action_index(const std::string& name) const {
  for (size_t i = 0; i < actions.size(); ++i)
    if (actions[i].name == name) return static_cast<int>(i);
  return -1;
}

const ActionModel* TaskModel::find_action(const std::string& name) const {
  int i = action_index(name);
  return i < 0 ? nullptr : &actions[i];
}

ActionModel* TaskModel::find_action(const std::string& name) {
  int i = action_index(name);
  return i < 0 ? nullptr : &actions[i];
}

const char* status_name(Status s) {
  switch (s) {
    case Status::Idle:
      return "IDLE";
    case Status::Running:
      return "RUNNING";
    case Status::Success:
      return "SUCCESS";
    case Status::Failure:
      return "FAILURE";
  }
  return "?";
}

PoseFrame rest_poses(const PoseTrack& track, int frames) {
  PoseFrame out;
  out.entities = track.entities;
  out.poses.resize(track.entities.size());
  const int n = std::min(frames, track.frames());
  for (int e = 0; e < static_cast<int>(track.entities.size()); ++e) {
    std::vector<double> axis[3];
    for (int f = 0; f < n; ++f) {
      const Pose p = track.pose(f, e);
      if (!p.valid()) continue;
      if (axis[0].empty()) out.poses[e].orientation = p.orientation;
      for (int k = 0; k < 3; ++k) axis[k].push_back(p.position[k]);
    }
    if (axis[0].empty()) continue;
    for (int k = 0; k < 3; ++k) {
      auto mid = axis[k].begin() + static_cast<long>(axis[k].size() / 2);
      std::nth_element(axis[k].begin(), mid, axis[k].end());
      out.poses[e].position[k] = *mid;
    }
  }
  return out;
}

}  // namespace ilbert
