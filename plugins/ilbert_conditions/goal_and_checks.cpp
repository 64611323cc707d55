// G (Alg. 1's and the final state's, its order), the noise margin of eq. 7's
// ranges, and the learn-time checks of Algorithm 1's output (a goal already
// holding at a start, a demonstration whose own replay would leave a guard).
// See docs/algorithms.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include "ilbert/error.hpp"
#include "ilbert_conditions/condition_learning.hpp"

namespace ilbert::conditions {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// G: a feature put back where it started moved away by more than this
// fraction of its value range (at least scale_floor) in every demonstration.
constexpr double kPutBack = 0.5;

// The frames [first, last] from a demonstration's first task segment to its last.
std::pair<int, int> task_span(const Demonstration& d, const std::vector<std::string>& seq) {
  int first = -1, last = -1;
  for (const auto& s : d.segments) {
    if (std::find(seq.begin(), seq.end(), s.action) == seq.end()) continue;
    if (first < 0) first = s.first;
    last = s.last;
  }
  return {first, last};
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}
}  // namespace

double measured_noise(const std::vector<Demonstration>& demos, int f, int window) {
  // The residual from a centred moving average keeps the noise and removes
  // the motion (a straight move's values are linear in time); the median
  // keeps the bends at a move's start and end from counting as noise.
  const int h = window / 2;
  std::vector<double> residuals;
  for (const auto& d : demos) {
    const int n = d.features.frames();
    for (int r = h; r + h < n; ++r) {
      const double x = d.features.values(r, f);
      if (std::isnan(x)) continue;
      double sum = 0;
      int used = 0;
      for (int k = r - h; k <= r + h; ++k)
        if (const double y = d.features.values(k, f); !std::isnan(y)) {
          sum += y;
          ++used;
        }
      if (used > h) residuals.push_back(std::abs(x - sum / used));
    }
  }
  if (residuals.size() < static_cast<std::size_t>(window)) return 0.0;
  return 1.4826 * percentile(std::move(residuals), 50.0);
}

Range ConditionLearning::with_margin(const Range& r, int f, const TaskModel& model) const {
  const double m = f >= 0 && static_cast<std::size_t>(f) < noise_.size()
                       ? params_.noise_margin * noise_[static_cast<std::size_t>(f)]
                       : 0.0;
  const Range domain = domain_for(model.features[static_cast<std::size_t>(f)]);
  return Range{std::max(r.lo - m, domain.lo), std::min(r.hi + m, domain.hi)};
}

void ConditionLearning::learn_goal(const std::vector<Demonstration>& demos,
                                   TaskModel& model) const {
  // Alg. 1's G is the last action's post-condition of the first
  // demonstration. With goal: final_state, demonstrations in different
  // orders (an order-free task) end with different actions: G keeps what
  // all of their last actions achieve (the features every one has a
  // post-condition on, the ranges' hull), not one demonstration's arbitrary
  // last object. With one order this is the paper's G; goal: last_action
  // keeps the paper's G (a mis-segmented last action would cut it).
  model.goal = model.find_action(model.sequences.front().back())->post;
  const ConditionSet last_post = model.goal;
  for (const auto& seq : model.sequences) {
    if (params_.goal != GoalMode::FinalState) break;
    const ActionModel* last = model.find_action(seq.back());
    ConditionSet shared;
    for (const Condition& c : model.goal)
      if (const Condition* o = find_condition(last->post, c.feature))
        shared.push_back(Condition{c.feature, hull(c.range, o->range)});
    model.goal = std::move(shared);
  }
  if (params_.goal == GoalMode::FinalState) {
    // What the task leaves changed in the world, and Alg. 1's G (without its
    // hand conditions with goal_hand false: the human's open hand is not the
    // robot's open gripper, whose exact value can sit at the edge).
    ConditionSet world = final_state_goal(demos, model);
    for (const Condition& c : model.goal)
      if ((params_.goal_hand || !is_hand(c.feature, model)) && !find_condition(world, c.feature))
        world.push_back(c);
    if (!world.empty()) model.goal = std::move(world);
    // The planner fixes G's conditions in order. GoalOrder::WorldFirst: the
    // world's part first; Demonstrated: in the order the first
    // demonstration achieves them (the position of the last action in its
    // sequence with a post-condition on the feature; the world's part first
    // at the same action), an order known to be free of conflicts; else
    // feature order.
    const auto& first = model.sequences.front();
    const auto achieved_at = [&](int f) {
      for (std::size_t i = first.size(); i-- > 0;)
        if (find_condition(model.find_action(first[i])->post, f)) return static_cast<int>(i);
      return static_cast<int>(first.size());
    };
    const auto key = [&](const Condition& c) {
      const bool hand = is_hand(c.feature, model);
      switch (params_.goal_order) {
        case GoalOrder::WorldFirst:
          return std::tuple(0, hand, c.feature);
        case GoalOrder::Demonstrated:
          return std::tuple(achieved_at(c.feature), hand, c.feature);
        case GoalOrder::LastActionFirst:
          // The final state's extra conditions first would make the planner
          // put an achiever of one of them (the carry, for the object's
          // place) first in the tree, its post side that one condition: it
          // is halted there, short of the post-conditions the last action's
          // guard needs (measured, docs/algorithms.md).
          return std::tuple(find_condition(last_post, c.feature) ? 0 : 1, false, c.feature);
        case GoalOrder::Features:
          break;
      }
      return std::tuple(0, false, c.feature);
    };
    std::sort(model.goal.begin(), model.goal.end(),
              [&](const Condition& x, const Condition& y) { return key(x) < key(y); });
  }
}

ConditionSet ConditionLearning::final_state_goal(const std::vector<Demonstration>& demos,
                                                 const TaskModel& model) const {
  // G's extension: what the demonstrations leave changed in the world. Per
  // demonstration, f's values from the first task frame to the last one are
  // one occurrence; f joins G when its start and end clusters are apart
  // (consistent_change, Abdo et al. 2013) and its end values agree (m3 < m3^+).
  // Hand features are not the world's: where the hand ends is not the task.
  ConditionSet goal;
  const int K = static_cast<int>(model.features.size());
  for (int f = 0; f < K; ++f) {
    if (is_hand(f, model)) continue;
    // Only what the demonstrated actions achieve: a side effect no action of
    // a demonstration has as a post-condition (the cube's distance to the
    // other bin) cannot be planned for.
    const bool achieved = std::all_of(
        model.sequences.begin(), model.sequences.end(), [&](const std::vector<std::string>& seq) {
          return std::any_of(seq.begin(), seq.end(), [&](const std::string& a) {
            return find_condition(model.find_action(a)->post, f) != nullptr;
          });
        });
    if (!achieved) continue;
    std::vector<Occurrence> occ;
    double lo = kInf, hi = -kInf;
    for (std::size_t v = 0; v < demos.size(); ++v) {
      const auto [first, last] = task_span(demos[v], model.sequences[v]);
      Occurrence o;
      for (int r = first; r >= 0 && r <= last; ++r)
        if (const double x = demos[v].features.values(r, f); !std::isnan(x)) {
          o.push_back(x);
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
      if (o.empty()) break;
      occ.push_back(std::move(o));
    }
    if (occ.size() != demos.size()) continue;  // not measured in every demonstration
    const double sc = std::max(hi > lo ? hi - lo : 0.0, params_.scale_floor);
    // Or f was taken away and put back in every demonstration (an object
    // lifted and set down on a mat as high as the table it came from): its
    // end is as deliberate as a change, and without it "the block on the
    // spot" held while the block was still carried above the spot.
    const bool put_back = std::all_of(occ.begin(), occ.end(), [&](const Occurrence& o) {
      const auto [mn, mx] = std::minmax_element(o.begin(), o.end());
      return *mx - *mn > kPutBack * sc;
    });
    if (!(consistent_change(occ, params_.delta, sc, params_.consistent_min_change) || put_back) ||
        !(metric_m3(occ, sc) < params_.m3_max))
      continue;
    const std::optional<Range> end = post_range(occ, params_.delta);
    std::vector<Occurrence> heads;
    for (const auto& o : occ)
      heads.emplace_back(o.begin(), o.begin() + std::min<std::size_t>(o.size(), params_.delta));
    const std::optional<Range> start = post_range(heads, params_.delta);
    Range g =
        widen(with_margin(*end, f, model), tau_for(model.features[static_cast<std::size_t>(f)]),
              start, domain_for(model.features[static_cast<std::size_t>(f)]));
    // The action that last changed f in a demonstration left it in its
    // post-condition range, and nothing changed it after: G holds that range
    // too, so the planner finds that action as the achiever of G (its post
    // inside G) rather than missing it by the noise between two end windows.
    for (const auto& seq : model.sequences)
      for (auto a = seq.rbegin(); a != seq.rend(); ++a)
        if (const Condition* c = find_condition(model.find_action(*a)->post, f)) {
          g = hull(g, c->range);
          break;
        }
    goal.push_back(Condition{f, g});
  }
  return goal;
}

void ConditionLearning::check_goal_at_start(const std::vector<Demonstration>& demos,
                                            const TaskModel& model) {
  for (std::size_t v = 0; v < demos.size(); ++v) {
    const Demonstration& d = demos[v];
    const auto [first, last] = task_span(d, model.sequences[v]);
    if (first < 0 || model.goal.empty()) continue;
    std::string held;
    bool all = true;
    for (const Condition& c : model.goal) {
      const double x = edge_mean(d.features, c.feature, first, last, params_.delta, false);
      if (!c.range.contains(x)) {
        all = false;
        break;
      }
      held += (held.empty() ? "" : ", ") + model.features[static_cast<std::size_t>(c.feature)] +
              " = " + number(x) + " in [" + number(c.range.lo) + ", " + number(c.range.hi) + "]";
    }
    if (!all) continue;
    // G keeps only what every demonstration changes: one that left the
    // objects where they were (a grasp that never held) leaves G with the
    // hand alone. With goal: final_state already set, do not suggest it.
    const std::string message =
        "the goal already holds at the start of the demonstration (" + held +
        "): the tree would succeed before doing anything; if a demonstration left the objects "
        "where they were, record it again; else add a feature the task changes" +
        (params_.goal == GoalMode::FinalState ? std::string(", ")
                                              : std::string(", use the learner's goal: "
                                                            "final_state, ")) +
        "or set goal_at_start: warn";
    if (params_.goal_at_start == GoalAtStart::Error)
      throw InputError(SourceLocation{d.id, 0, 0}, message);
    warnings_.push_back(LearnWarning{d.id, message});
  }
}

void ConditionLearning::check_replays(const std::vector<Demonstration>& demos,
                                      const TaskModel& model) {
  // A robot replaying a demonstration follows its values without the
  // tracking noise. Where every occurrence's trend (a moving average over
  // kTrend frames, longer than the noise's correlation) leaves the action's
  // guard inside the move, outlier removal cut a bend of the feature along
  // the move and a replay halts there. Warn with the smallest margin by which
  // an occurrence leaves it.
  constexpr int kTrend = 15;
  for (const ActionModel& a : model.actions) {
    for (const Condition& c : a.pre) {
      const Range g = guard_range(a, c);
      double least = kInf;
      int occurrences = 0;
      for (const auto& d : demos)
        for (const auto& s : d.segments) {
          if (s.action != a.name) continue;
          ++occurrences;
          double excess = 0;
          for (int r = s.first + kTrend / 2; r <= s.last - kTrend / 2; ++r) {
            double sum = 0;
            int n = 0;
            for (int k = r - kTrend / 2; k <= r + kTrend / 2; ++k)
              if (const double x = d.features.values(k, c.feature); !std::isnan(x)) {
                sum += x;
                ++n;
              }
            if (n == 0) continue;
            excess = std::max({excess, g.lo - sum / n, sum / n - g.hi});
          }
          least = std::min(least, excess);
        }
      if (occurrences > 0 && least > 0 && least < kInf)
        warnings_.push_back(LearnWarning{
            "", "every demonstration of '" + a.name + "' leaves its guard on '" +
                    model.features[static_cast<std::size_t>(c.feature)] + "' [" + number(g.lo) +
                    ", " + number(g.hi) + "] by at least " + number(least) +
                    " inside the move: an exact replay would be halted there; widen the "
                    "feature's tau or valid range"});
    }
  }
}

}  // namespace ilbert::conditions
