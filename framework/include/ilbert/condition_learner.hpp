// Condition learner plugins turn segmented demonstrations into ActionModels,
// start conditions S(d) and a goal G (paper Alg. 1).
#pragma once

#include <vector>

#include "ilbert/action_model.hpp"
#include "ilbert/plugin.hpp"

namespace ilbert {

class ConditionLearner : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::ConditionLearner;

  /// All demonstrations share the same feature columns. Throws InputError if
  /// a demonstration is unusable (no segments, segments outside the frames).
  virtual TaskModel learn(const std::vector<Demonstration>& demos) = 0;

  /// Re-runs the adjacency step of Alg. 1 over model.sequences after a change
  /// to some ranges (refinement), so adjacent actions' conditions fit again.
  virtual void adapt_adjacent(TaskModel& model) const = 0;
};

}  // namespace ilbert
