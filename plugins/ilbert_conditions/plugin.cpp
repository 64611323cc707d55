// Condition learner plugin: the paper's Algorithm 1 (condition_learning.hpp).
// Per-feature tau and omega come from the pipeline's feature declarations.
#include <spdlog/spdlog.h>

#include "ilbert/condition_learner.hpp"
#include "ilbert/features.hpp"
#include "ilbert/params.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert_conditions/condition_learning.hpp"

namespace {

using namespace ilbert;
using namespace ilbert::conditions;

// The params of Alg. 1, declared once: schema, struct and docs table.
const Params<LearnerParams>& learner_params() {
  // clang-format off
  static const auto p = Params<LearnerParams>("ilbert_conditions params (paper Alg. 1)")
      .choice("adapt_scope", &LearnerParams::adapt_scope, {{"all_features", AdaptScope::AllFeatures}, {"next_post", AdaptScope::NextPost}}, "Features of the next action's pre-condition widened by the adjacency step of Alg. 1 (next_post = as printed).")
      .add("consistent_min_change", &LearnerParams::consistent_min_change, "Extension: minimum normalised distance between start and end cluster means.").min(0)
      .add("consistent_min_tau", &LearnerParams::consistent_min_tau, "Extension: the start and end cluster means also differ by at least this many tau(f): a classifier's boundary a few frames into the next action's motion is no post-condition; 0: off.").min(0)
      .add("delta", &LearnerParams::delta, "Frames at the end of an occurrence that form the post-condition (eq. 7).").min(1)
      .choice("goal", &LearnerParams::goal, {{"last_action", GoalMode::LastAction}, {"final_state", GoalMode::FinalState}}, "G: the post-condition of the first demonstration's last action (Alg. 1), or every object feature whose final value is consistent over the demonstrations and differs from the start, with that post-condition's object features (docs/algorithms.md).")
      .choice("goal_at_start", &LearnerParams::goal_at_start, {{"error", GoalAtStart::Error}, {"warn", GoalAtStart::Warn}}, "A goal that already holds at a demonstration's start: an error naming the demonstration and features, or a warning.")
      .add("goal_hand", &LearnerParams::goal_hand, "goal final_state: keep the hand conditions of the last action's post-condition in G (false: G is the world's only).")
      .choice("goal_order", &LearnerParams::goal_order, {{"features", GoalOrder::Features}, {"world_first", GoalOrder::WorldFirst}, {"demonstrated", GoalOrder::Demonstrated}, {"last_action_first", GoalOrder::LastActionFirst}}, "The order of G's conditions, which the planner fixes in turn: the features' order, object features before hand features, the order the first demonstration achieves them in, or Alg. 1's G (the last action's post-condition) before what the final state adds.")
      .add("ignore_actions", &LearnerParams::ignore_actions, "Segment labels that are not task actions (case-insensitive).")
      .add("m1_min", &LearnerParams::m1_min, "m1^- of eq. 6: minimum mean normalised start-end change.")
      .add("m2_max", &LearnerParams::m2_max, "m2^+ of eq. 6: maximum fraction of changing frames (above: noise).")
      .add("m2_min", &LearnerParams::m2_min, "m2^- of eq. 6: minimum fraction of changing frames.")
      .add("m2_range_fraction", &LearnerParams::m2_range_fraction, "Threshold fraction of the value range for m2_threshold: range_fraction.").min(0)
      .choice("m2_threshold", &LearnerParams::m2_threshold, {{"mean_rate", M2Threshold::MeanRate}, {"range_fraction", M2Threshold::RangeFraction}, {"literal", M2Threshold::Literal}}, "Eq. 4's change threshold: R / mean occurrence length, m2_range_fraction * R, or the printed 1 / R (docs/algorithms.md).")
      .add("m3_max", &LearnerParams::m3_max, "m3^+ of eq. 6: maximum variance of the normalised end values.")
      .add("noise_margin", &LearnerParams::noise_margin, "Eq. 7's ranges (and G's) reach this many measured noise deviations of the feature beyond the demonstrated extremes, so the noise-free value a robot sees lies inside; 0: eq. 7 as printed (docs/algorithms.md).").min(0)
      .add("percentile_high", &LearnerParams::percentile_high, "Outlier removal: values above this percentile are dropped.").min(0).max(100)
      .add("percentile_low", &LearnerParams::percentile_low, "Outlier removal: values below this percentile are dropped.").min(0).max(100)
      .choice("pre_features", &LearnerParams::pre_features, {{"all", PreFeatures::All}, {"consistent", PreFeatures::Consistent}, {"hand_and_consistent", PreFeatures::HandAndConsistent}}, "F_pre(a): every feature (all: the paper); the features whose values at a's start agree over its occurrences (consistent); or the hand's own state (features of hand landmarks only, the finger distance) as in the paper and of the others those whose start values agree (hand_and_consistent: where the objects were put is no condition unless every demonstration agrees).")
      .add("pre_spread", &LearnerParams::pre_spread, "pre_features consistent: a feature is a pre-condition of an action when its start values over the action's occurrences agree within this (feature units); 0: within the feature's tau.").min(0)
      .choice("relevance", &LearnerParams::relevance, {{"paper", Relevance::Paper}, {"paper_or_consistent", Relevance::PaperOrConsistent}}, "Post-condition relevance: eq. 6 (paper), or eq. 6 or a consistent start/end cluster separation (paper_or_consistent: also a change within a few frames of a long segment, a block landing after the release; docs/algorithms.md).")
      .add("scale_floor", &LearnerParams::scale_floor, "m1 and m3 use values divided by the feature's range over the action's occurrences, but at least this (feature units).").above(0)
      .add("tau", &LearnerParams::tau, "tau(f): minimum width of an initial range (feature units, m); a feature's own tau in the pipeline overrides it.").min(0)
      .add("tau_exempt", &LearnerParams::tau_exempt, "Features whose ranges are never widened (the paper exempts the finger distance; a feature's tau: 0 in the pipeline does the same).");
  // clang-format on
  return p;
}

class IlbertConditions : public ConditionLearner {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    const LearnerParams p = learner_params().read(params, context.where);
    std::vector<FeatureParams> features;
    if (context.pipeline)
      for (const auto& f : context.pipeline->features) {
        if (!f.for_conditions()) continue;
        bool hand = false, hand_only = !f.operands.empty();
        for (int o : f.operands) {
          const bool h = o >= 0 && context.pipeline->entities[static_cast<std::size_t>(o)].hand;
          hand = hand || h;
          hand_only = hand_only && h;
        }
        features.push_back(
            FeatureParams{f.name, f.tau, f.valid, feature_domain(f), hand, hand_only});
      }
    std::vector<SkillBinding> skills;
    std::vector<FeatureMember> members;
    if (context.pipeline) {
      for (const auto& a : context.pipeline->actions)
        if (!a.skill.empty()) skills.push_back(SkillBinding{a.name, a.skill, a.binding});
      for (const auto& f : context.pipeline->features)
        if (!f.family.empty() && f.for_conditions())
          members.push_back(FeatureMember{f.name, f.family, f.binding});
    }
    try {
      learning_ = ConditionLearning(p, features);
      learning_.set_roles(std::move(skills), std::move(members));
    } catch (const InputError& e) {
      throw InputError(context.where, e.message());
    }
  }

  TaskModel learn(const std::vector<Demonstration>& demos) override {
    TaskModel model = learning_.learn(demos);
    for (const auto& w : learning_.warnings())
      spdlog::warn("learn: {}{}", w.demo.empty() ? "" : w.demo + ": ", w.message);
    // The relevance decisions, for `ilbert -v learn`.
    for (const auto& a : learning_.report())
      for (const auto& f : a.features)
        spdlog::info("learn: {} {}: m1 {:.3f} m2 {:.3f} m3 {:.3f} eq6 {} consistent {} post {}",
                     a.action, f.feature, f.metrics.m1, f.metrics.m2, f.metrics.m3, f.paper,
                     f.consistent, f.relevant);
    return model;
  }

  void adapt_adjacent(TaskModel& model) const override { learning_.adapt_adjacent(model); }

 private:
  ConditionLearning learning_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(IlbertConditions, "ilbert_conditions", "1.0.0", learner_params())
