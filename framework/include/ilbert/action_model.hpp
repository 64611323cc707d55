// What the condition learner produces (paper Alg. 1): per action a pre- and a
// post-condition, start conditions S(d) and the goal G.
#pragma once

#include <string>
#include <vector>

#include "ilbert/feature_series.hpp"
#include "ilbert/range.hpp"
#include "ilbert/segment.hpp"

namespace ilbert {

/// C_pre(a) over all features (F_pre(a) = F) and C_post(a) over the relevant
/// subset F_post(a) (eq. 2, 6, 7).
struct ActionModel {
  std::string name;
  ConditionSet pre;
  ConditionSet post;
  bool operator==(const ActionModel&) const = default;
};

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
};

}  // namespace ilbert
