// The paper's Algorithm 1 (§3.2.1): continuous pre- and post-conditions of
// every demonstrated action, start conditions S(d) and goal G, from segmented
// demonstrations. Every number of the paper is a parameter with the paper's
// value as default. Choices where the paper is ambiguous are documented in
// docs/algorithms.md, next to the equation they concern.
#pragma once

#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ilbert/action_model.hpp"
#include "ilbert/pipeline.hpp"

namespace ilbert::conditions {

/// How eq. 4 decides that a frame "changes" the feature.
enum class M2Threshold {
  MeanRate,       // |central difference| > R / mean steps: faster than the average pace
                  // needed to cross the value range R within an occurrence (default)
  RangeFraction,  // |central difference| > m2_range_fraction * R
  Literal,        // |central difference| > 1 / R, as printed (unit-dependent)
};

/// Which features Alg. 1's adjacency step widens in the next action's pre.
enum class AdaptScope {
  AllFeatures,  // every feature of the next action's pre-condition (default)
  NextPost,     // only f in F_post(next action), as printed in Alg. 1
};

/// Which features become post-conditions.
enum class Relevance {
  Paper,              // eq. 6 only, as in the paper (default)
  PaperOrConsistent,  // eq. 6, or a consistent start/end cluster separation (extension)
};

/// What G is (Alg. 1 and its extension, docs/algorithms.md).
enum class GoalMode {
  LastAction,  // C_post of the last action of the first demonstration, as in Alg. 1
  FinalState,  // that, and every object feature whose final value is consistent and changed
};

/// Which features enter C_pre(a).
enum class PreFeatures {
  All,         // F_pre(a) = F, as in the paper
  Consistent,  // the features whose values at a's start agree over its occurrences
  /// The hand's own state (a feature of hand landmarks only, the finger
  /// distance: what the hand must be like for the action), as in the paper,
  /// and of the other features those whose start values agree: where the
  /// objects were put is no condition unless every demonstration agrees on
  /// it.
  HandAndConsistent,
};

/// The order of G's conditions, which is the order the planner fixes them in.
enum class GoalOrder {
  Features,      // the features' order
  WorldFirst,    // object features first, then hand features
  Demonstrated,  // in the order the first demonstration achieves them
  /// Alg. 1's G (the post-condition of the first demonstration's last
  /// action) first, then what the final state adds: the planner chains
  /// back from the last action as with the paper's G.
  LastActionFirst,
};

/// What a goal that already holds at a demonstration's start is.
enum class GoalAtStart { Error, Warn };

struct LearnerParams {
  double m1_min = 0.33;  // m1^-  (eq. 6)
  double m2_min = 0.2;   // m2^-
  double m2_max = 0.8;   // m2^+
  double m3_max = 0.2;   // m3^+
  int delta = 3;         // frames at the end of an occurrence that form the post-condition (eq. 7)
  double percentile_low = 5.0;          // outliers: values below this percentile ...
  double percentile_high = 95.0;        // ... or above this one are removed
  double tau = 0.015;                   // tau(f): minimum initial range width (feature units)
  std::vector<std::string> tau_exempt;  // features without tau widening (the pipeline's tau: 0 too)
  M2Threshold m2_threshold = M2Threshold::MeanRate;
  double m2_range_fraction = 0.02;  // for M2Threshold::RangeFraction
  /// m1 and m3 compare values normalised by the feature's value range over
  /// the action's occurrences, but by at least this much (feature units).
  double scale_floor = 0.05;
  AdaptScope adapt_scope = AdaptScope::AllFeatures;
  /// The defaults are the setting measured on people's demonstrations over
  /// every shipped task (docs/tasks.md); the paper's own is relevance Paper,
  /// pre_features All, which the paper-fidelity pipelines name.
  Relevance relevance = Relevance::PaperOrConsistent;
  /// Extension: minimum normalised distance between the start and end
  /// cluster means for a consistent change.
  double consistent_min_change = 0.05;
  /// Extension: and by at least this many tau(f) (feature units). A segment
  /// boundary that a classifier puts a few frames into the next action's
  /// motion (the lift after a grasp, the hand's way back after a release)
  /// shows that motion's beginning as a small consistent change; a change
  /// below the learner's own resolution tau(f) is no post-condition. 0: off
  /// (a task whose actions achieve changes below tau, e.g. a 5 mm landing).
  double consistent_min_tau = 0.0;
  GoalMode goal = GoalMode::FinalState;
  PreFeatures pre_features = PreFeatures::HandAndConsistent;
  /// PreFeatures::Consistent: f is in F_pre(a) when its start values over
  /// a's occurrences agree within this (feature units); 0: within tau(f).
  double pre_spread = 0.0;
  GoalAtStart goal_at_start = GoalAtStart::Error;
  GoalOrder goal_order = GoalOrder::Features;
  /// GoalMode::FinalState: keep the hand conditions of Alg. 1's G.
  bool goal_hand = true;
  /// Eq. 7's ranges (and G's final-state ranges) reach this many measured
  /// noise deviations of the feature beyond the demonstrated extremes
  /// (measured_noise): a robot without tracking noise sees the noise-free
  /// value, which a few noisy samples' min and max do not bracket. 0: eq. 7
  /// as printed.
  double noise_margin = 2.0;
  /// Segments of these actions (case-insensitive) are not actions of the task.
  std::vector<std::string> ignore_actions{"nothing"};
};

/// Per-feature settings from the pipeline (FeatureSpec): a tau override,
/// the value constraints omega1(f), omega2(f), and the values the feature's
/// kind can take (feature_domain: a distance is never negative).
struct FeatureParams {
  std::string name;
  std::optional<double> tau;
  std::optional<Range> valid;
  Range domain;
  bool hand = false;       // an operand is a hand landmark: never a final-state goal feature
  bool hand_only = false;  // every operand is a hand landmark: the hand's own state (aperture)
};

/// One feature's values over one action occurrence, in frame order.
using Occurrence = std::vector<double>;

// ---- Building blocks, each one step of Alg. 1 --------------------------------

/// The p-th percentile (0..100) by linear interpolation between closest
/// ranks (numpy's default). Throws LogicError on an empty input.
double percentile(std::vector<double> values, double p);

/// Drops NaN, values outside `valid` (omega1, omega2) and then values below
/// the p_low-th or above the p_high-th percentile of all remaining values of
/// all occurrences. Occurrences keep their order; removed frames are skipped.
std::vector<Occurrence> remove_outliers(const std::vector<Occurrence>& occurrences,
                                        const std::optional<Range>& valid, double p_low,
                                        double p_high);

struct Metrics {
  double m1 = 0, m2 = 0, m3 = 0;
};

/// eq. 3: mean |end - start| over occurrences, divided by `scale`.
double metric_m1(const std::vector<Occurrence>& occurrences, double scale);
/// eq. 4: mean over occurrences of the fraction of inner frames whose central
/// difference exceeds the threshold (see M2Threshold). 0 if the values never vary.
double metric_m2(const std::vector<Occurrence>& occurrences, M2Threshold mode,
                 double range_fraction);
/// eq. 5: population variance of the end values, divided by scale^2.
double metric_m3(const std::vector<Occurrence>& occurrences, double scale);
/// eq. 6.
bool paper_relevant(const Metrics& m, const LearnerParams& p);
/// Extension: the end values (mean of the last delta) and start values (mean
/// of the first delta) form disjoint clusters over the occurrences, and their
/// means differ by more than min_change * scale.
bool consistent_change(const std::vector<Occurrence>& occurrences, int delta, double scale,
                       double min_change);

/// eq. 7: [min, max] of all values but the last delta of each occurrence
/// (pre), of the last delta (post). nullopt if there are no such values.
std::optional<Range> pre_range(const std::vector<Occurrence>& occurrences, int delta);
std::optional<Range> post_range(const std::vector<Occurrence>& occurrences, int delta);

/// Non-overlap post-processing: cuts `pre` back to its larger part outside
/// `post`; if pre lies inside post, cuts post back instead. Returns false if
/// the two are equal and cannot be separated.
bool separate(Range& pre, Range& post);

/// Widening below tau: a range narrower than tau grows to width tau, away
/// from `avoid` when avoid lies on one side of it, else symmetrically; then
/// it is moved inside `domain` (a distance near 0 grows upwards, not to
/// negative values), without reaching into `avoid`, and cut to `domain`
/// where that is not enough.
Range widen(Range r, double tau, const std::optional<Range>& avoid, const Range& domain = {});

/// A skill's binding (pipeline actions declared with roles): pick(object=cube_a)
/// is a binding of skill pick. All bindings of a skill are learned as one model.
struct SkillBinding {
  std::string action;  // the bound action's name
  std::string skill;
  RoleBinding binding;
};

/// A member of a feature family (pipeline features declared with roles).
struct FeatureMember {
  std::string feature;  // the member's name
  std::string family;   // the declared name, e.g. dis_hand_{object}
  RoleBinding binding;
};

// ---- The whole algorithm -------------------------------------------------------

struct FeatureReport {
  std::string feature;
  Metrics metrics;
  bool paper = false;       // eq. 6
  bool consistent = false;  // extension criterion (computed always)
  bool relevant = false;    // in F_post(a)
  bool separated = true;    // pre and post could be made disjoint
  bool in_pre = true;       // in F_pre(a) (PreFeatures)
  int values = 0;           // values left after outlier removal
};

struct ActionReport {
  std::string action;
  int occurrences = 0;
  std::vector<FeatureReport> features;
};

/// Learn-time findings that do not stop learning (GoalAtStart::Warn, guards
/// a demonstration's own replay leaves), one line each.
struct LearnWarning {
  std::string demo;  // the demonstration it concerns, or empty
  std::string message;
};

class ConditionLearning {
 public:
  explicit ConditionLearning(LearnerParams params = {}, std::vector<FeatureParams> features = {});

  /// Alg. 1 over all demonstrations (same feature columns each). Throws
  /// InputError naming the demonstration if it has other feature names, no
  /// segments of a task action, or segments outside its frames.
  TaskModel learn(const std::vector<Demonstration>& demos);

  /// Skills and feature families: occurrences of every binding of a skill
  /// feed one model, read on the family members of each binding's values.
  void set_roles(std::vector<SkillBinding> actions, std::vector<FeatureMember> features);

  /// Alg. 1's adjacency loop over model.sequences: widens each next action's
  /// pre-condition by the previous action's post (if it changes f) or pre.
  void adapt_adjacent(TaskModel& model) const;

  /// The metrics and decisions of the last learn(), per action and feature.
  const std::vector<ActionReport>& report() const { return report_; }
  const std::vector<LearnWarning>& warnings() const { return warnings_; }
  const LearnerParams& params() const { return params_; }

  /// tau(f) for a feature name: the pipeline override, 0 if exempt, else params.tau.
  double tau_for(const std::string& feature) const;
  /// The feature's domain from the pipeline (unbounded if not given).
  Range domain_for(const std::string& feature) const;

 private:
  LearnerParams params_;
  std::vector<FeatureParams> features_;
  std::vector<ActionReport> report_;
  std::vector<LearnWarning> warnings_;
  std::vector<SkillBinding> skills_;
  std::vector<FeatureMember> members_;

  // What one model is learned for: a skill's bindings (or one plain action)
  // and, per condition slot, the feature column each binding reads.
  struct Slot {
    std::string name;          // feature or family name
    std::vector<int> columns;  // per binding of the group
  };
  struct Group {
    std::string name;                  // skill or action
    std::vector<std::string> actions;  // its bound actions
    std::vector<Slot> slots;
  };
  std::vector<Group> groups(const std::vector<std::string>& shown,
                            const std::vector<std::string>& features) const;

  // G (Alg. 1's, with goal: final_state the world's too) and its order.
  void learn_goal(const std::vector<Demonstration>& demos, TaskModel& model) const;
  ConditionSet final_state_goal(const std::vector<Demonstration>& demos,
                                const TaskModel& model) const;
  void check_goal_at_start(const std::vector<Demonstration>& demos, const TaskModel& model);
  void check_replays(const std::vector<Demonstration>& demos, const TaskModel& model);
  bool is_hand(int feature, const TaskModel& model) const;
  bool is_hand_only(int feature, const TaskModel& model) const;
  // eq. 7's range r extended by noise_margin * noise_[f], inside f's domain.
  Range with_margin(const Range& r, int f, const TaskModel& model) const;
  std::vector<double> noise_;  // measured_noise per column, set by learn()
  // One pass of Alg. 1; learn() runs a second when contacts_ is not empty.
  TaskModel learn_pass(const std::vector<Demonstration>& demos);
  // The hand-to-object distances some action's post-condition brings to
  // the least values the demonstrations show (a reach ends at the object):
  // where those are a contact (PreFeatures::HandAndConsistent).
  std::set<int> contacts_;
};

/// The tracking noise of column f (feature units): the robust standard
/// deviation (1.4826 * median absolute deviation) of the values' residuals
/// from their centred moving average over `window` frames, pooled over all
/// demonstrations. 0 if fewer than `window` frames are measured.
double measured_noise(const std::vector<Demonstration>& demos, int f, int window = 15);

/// The mean of the first (or last) `delta` measured values of frames
/// [first, last] of column f; NaN if none is measured.
double edge_mean(const FeatureSeries& s, int f, int first, int last, int delta, bool at_end);

}  // namespace ilbert::conditions
