// What the condition learner produces (paper Alg. 1): per action a pre- and a
// post-condition, start conditions S(d) and the goal G.
#pragma once

#include <string>
#include <vector>

#include "ilbert/feature_series.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/range.hpp"
#include "ilbert/segment.hpp"

namespace ilbert {

/// C_pre(a) over all features (F_pre(a) = F) and C_post(a) over the relevant
/// subset F_post(a) (eq. 2, 6, 7).
struct ActionModel {
  std::string name;
  ConditionSet pre;
  ConditionSet post;
  /// The longest a demonstration of it took (seconds); 0 if unknown (an
  /// action added by refinement, a model of an older ilbert). The default
  /// timeout of a run without a teacher derives from it (default_timeout).
  double demonstrated_s = 0.0;
  bool operator==(const ActionModel&) const = default;
};

/// The range an action's guard checks on `pre.feature` while it decides to
/// run and while it runs: its pre-condition and, for a feature the action
/// changes (one in F_post(a)), the hull of its pre- and post-condition,
/// reaching past the post range on its far side (the side the post range
/// lies towards from the pre range) by Alg. 3's margin, 0.1 |v|, or the post
/// range's width where less (an overshoot; never below 0 from a range of
/// non-negative values). A robot's features do not reach their post-ranges
/// together; with the separated ranges of Alg. 1 alone the first feature to
/// arrive would make the guard fail and halt the action short of its end
/// (docs/algorithms.md).
Range guard_range(const ActionModel& action, const Condition& pre);

/// How long an action of a run without a teacher may run in total since it
/// last succeeded (across restarts) when its pipeline action has no
/// `timeout`: 3 times its longest demonstration, at least 10 s; 0 (no limit)
/// if its demonstrations are unknown.
double default_timeout(const ActionModel& action);

/// Everything learned about a task. Feature indices in every Condition refer
/// to `features`.
struct TaskModel {
  std::vector<std::string> features;
  std::vector<ActionModel> actions;
  std::vector<ConditionSet> starts;                 // S(d), one per demonstration
  ConditionSet goal;                                // G
  std::vector<std::vector<std::string>> sequences;  // shown action order per demo

  int action_index(const std::string& name) const;  // -1 if absent
  const ActionModel* find_action(const std::string& name) const;
  ActionModel* find_action(const std::string& name);
};

/// One segmented demonstration as the learner sees it: the condition features
/// and the action segments over them.
struct Demonstration {
  std::string id;  // e.g. "p03_d2"
  FeatureSeries features;
  Segmentation segments;
  /// Where the entities rested before the first action (per entity the
  /// median of its first valid positions; rest_poses): the rehearsal
  /// replays the demonstration from there. Empty if unknown.
  PoseFrame start;
  /// The entities' poses (the extractor's track): learned motions read the
  /// hand's path from it. May be empty (a demonstration built in a test).
  PoseTrack track;
};

/// The entities' rest poses at the start of `track`: per entity, the median
/// position (per axis) of its valid poses among the first `frames` frames
/// and the orientation of the first of them; an entity never seen there
/// keeps a NaN position.
PoseFrame rest_poses(const PoseTrack& track, int frames = 15);

}  // namespace ilbert
