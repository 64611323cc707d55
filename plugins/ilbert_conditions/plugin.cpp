// Condition learner plugin: the paper's Algorithm 1 (condition_learning.hpp).
// Per-feature tau and omega come from the pipeline's feature declarations.
#include <spdlog/spdlog.h>

#include "ilbert/condition_learner.hpp"
#include "ilbert/features.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert_conditions/condition_learning.hpp"

namespace {

using namespace ilbert;
using namespace ilbert::conditions;

template <typename Enum>
Enum parse_choice(const YAML::Node& node, const std::vector<std::pair<std::string, Enum>>& choices,
                  const PluginContext& ctx) {
  const auto text = node.as<std::string>();
  for (const auto& [name, value] : choices)
    if (name == text) return value;
  throw InputError(ctx.where, "unknown choice '" + text + "'");
}

class IlbertConditions : public ConditionLearner {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    LearnerParams p;
    auto num = [&](const char* key, double& out) {
      if (params[key]) out = params[key].as<double>();
    };
    num("m1_min", p.m1_min);
    num("m2_min", p.m2_min);
    num("m2_max", p.m2_max);
    num("m3_max", p.m3_max);
    num("percentile_low", p.percentile_low);
    num("percentile_high", p.percentile_high);
    num("tau", p.tau);
    num("m2_range_fraction", p.m2_range_fraction);
    num("scale_floor", p.scale_floor);
    num("consistent_min_change", p.consistent_min_change);
    num("consistent_min_tau", p.consistent_min_tau);
    num("pre_spread", p.pre_spread);
    num("noise_margin", p.noise_margin);
    if (params["delta"]) p.delta = params["delta"].as<int>();
    if (params["tau_exempt"]) p.tau_exempt = params["tau_exempt"].as<std::vector<std::string>>();
    if (params["ignore_actions"])
      p.ignore_actions = params["ignore_actions"].as<std::vector<std::string>>();
    if (params["m2_threshold"])
      p.m2_threshold = parse_choice<M2Threshold>(params["m2_threshold"],
                                                 {{"mean_rate", M2Threshold::MeanRate},
                                                  {"range_fraction", M2Threshold::RangeFraction},
                                                  {"literal", M2Threshold::Literal}},
                                                 context);
    if (params["adapt_scope"])
      p.adapt_scope = parse_choice<AdaptScope>(
          params["adapt_scope"],
          {{"all_features", AdaptScope::AllFeatures}, {"next_post", AdaptScope::NextPost}},
          context);
    if (params["relevance"])
      p.relevance = parse_choice<Relevance>(
          params["relevance"],
          {{"paper", Relevance::Paper}, {"paper_or_consistent", Relevance::PaperOrConsistent}},
          context);
    if (params["goal"])
      p.goal = parse_choice<GoalMode>(
          params["goal"],
          {{"last_action", GoalMode::LastAction}, {"final_state", GoalMode::FinalState}}, context);
    if (params["pre_features"])
      p.pre_features =
          parse_choice<PreFeatures>(params["pre_features"],
                                    {{"all", PreFeatures::All},
                                     {"consistent", PreFeatures::Consistent},
                                     {"hand_and_consistent", PreFeatures::HandAndConsistent}},
                                    context);
    if (params["goal_at_start"])
      p.goal_at_start = parse_choice<GoalAtStart>(
          params["goal_at_start"], {{"error", GoalAtStart::Error}, {"warn", GoalAtStart::Warn}},
          context);
    if (params["goal_hand"]) p.goal_hand = params["goal_hand"].as<bool>();
    if (params["goal_order"])
      p.goal_order = parse_choice<GoalOrder>(params["goal_order"],
                                             {{"features", GoalOrder::Features},
                                              {"world_first", GoalOrder::WorldFirst},
                                              {"demonstrated", GoalOrder::Demonstrated},
                                              {"last_action_first", GoalOrder::LastActionFirst}},
                                             context);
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

ILBERT_REGISTER_PLUGIN(IlbertConditions, "ilbert_conditions", "1.0.0", R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "title": "ilbert_conditions params (paper Alg. 1)",
  "type": "object",
  "additionalProperties": false,
  "properties": {
    "m1_min": {"type": "number", "default": 0.33, "description": "m1^- of eq. 6: minimum mean normalised start-end change."},
    "m2_min": {"type": "number", "default": 0.2, "description": "m2^- of eq. 6: minimum fraction of changing frames."},
    "m2_max": {"type": "number", "default": 0.8, "description": "m2^+ of eq. 6: maximum fraction of changing frames (above: noise)."},
    "m3_max": {"type": "number", "default": 0.2, "description": "m3^+ of eq. 6: maximum variance of the normalised end values."},
    "delta": {"type": "integer", "minimum": 1, "default": 3, "description": "Frames at the end of an occurrence that form the post-condition (eq. 7)."},
    "percentile_low": {"type": "number", "minimum": 0, "maximum": 100, "default": 5, "description": "Outlier removal: values below this percentile are dropped."},
    "percentile_high": {"type": "number", "minimum": 0, "maximum": 100, "default": 95, "description": "Outlier removal: values above this percentile are dropped."},
    "tau": {"type": "number", "minimum": 0, "default": 0.015, "description": "tau(f): minimum width of an initial range (feature units, m); a feature's own tau in the pipeline overrides it."},
    "tau_exempt": {"type": "array", "items": {"type": "string"}, "default": [], "description": "Features whose ranges are never widened (the paper exempts the finger distance; a feature's tau: 0 in the pipeline does the same)."},
    "goal": {"type": "string", "enum": ["last_action", "final_state"], "default": "final_state", "description": "G: the post-condition of the first demonstration's last action (Alg. 1), or every object feature whose final value is consistent over the demonstrations and differs from the start, with that post-condition's object features (docs/algorithms.md)."},
    "pre_features": {"type": "string", "enum": ["all", "consistent", "hand_and_consistent"], "default": "hand_and_consistent", "description": "F_pre(a): every feature (all: the paper); the features whose values at a's start agree over its occurrences (consistent); or the hand's own state (features of hand landmarks only, the finger distance) as in the paper and of the others those whose start values agree (hand_and_consistent: where the objects were put is no condition unless every demonstration agrees)."},
    "pre_spread": {"type": "number", "minimum": 0, "default": 0, "description": "pre_features consistent: a feature is a pre-condition of an action when its start values over the action's occurrences agree within this (feature units); 0: within the feature's tau."},
    "noise_margin": {"type": "number", "minimum": 0, "default": 2, "description": "Eq. 7's ranges (and G's) reach this many measured noise deviations of the feature beyond the demonstrated extremes, so the noise-free value a robot sees lies inside; 0: eq. 7 as printed (docs/algorithms.md)."},
    "goal_hand": {"type": "boolean", "default": true, "description": "goal final_state: keep the hand conditions of the last action's post-condition in G (false: G is the world's only)."},
    "goal_order": {"type": "string", "enum": ["features", "world_first", "demonstrated", "last_action_first"], "default": "features", "description": "The order of G's conditions, which the planner fixes in turn: the features' order, object features before hand features, the order the first demonstration achieves them in, or Alg. 1's G (the last action's post-condition) before what the final state adds."},
    "goal_at_start": {"type": "string", "enum": ["error", "warn"], "default": "error", "description": "A goal that already holds at a demonstration's start: an error naming the demonstration and features, or a warning."},
    "m2_threshold": {"type": "string", "enum": ["mean_rate", "range_fraction", "literal"], "default": "mean_rate", "description": "Eq. 4's change threshold: R / mean occurrence length, m2_range_fraction * R, or the printed 1 / R (docs/algorithms.md)."},
    "m2_range_fraction": {"type": "number", "minimum": 0, "default": 0.02, "description": "Threshold fraction of the value range for m2_threshold: range_fraction."},
    "scale_floor": {"type": "number", "exclusiveMinimum": 0, "default": 0.05, "description": "m1 and m3 use values divided by the feature's range over the action's occurrences, but at least this (feature units)."},
    "adapt_scope": {"type": "string", "enum": ["all_features", "next_post"], "default": "all_features", "description": "Features of the next action's pre-condition widened by the adjacency step of Alg. 1 (next_post = as printed)."},
    "relevance": {"type": "string", "enum": ["paper", "paper_or_consistent"], "default": "paper_or_consistent", "description": "Post-condition relevance: eq. 6 (paper), or eq. 6 or a consistent start/end cluster separation (paper_or_consistent: also a change within a few frames of a long segment, a block landing after the release; docs/algorithms.md)."},
    "consistent_min_change": {"type": "number", "minimum": 0, "default": 0.05, "description": "Extension: minimum normalised distance between start and end cluster means."},
    "consistent_min_tau": {"type": "number", "minimum": 0, "default": 0, "description": "Extension: the start and end cluster means also differ by at least this many tau(f): a classifier's boundary a few frames into the next action's motion is no post-condition; 0: off."},
    "ignore_actions": {"type": "array", "items": {"type": "string"}, "default": ["nothing"], "description": "Segment labels that are not task actions (case-insensitive)."}
  }
})json")
