// Goal learning (goal: last_action | final_state), the goal-at-start check,
// the pre-condition feature selection and the replay check of the learner
// (issue 12), on a hand-made place task: reach, grasp, carry, release. The
// hand ends open, as it started: the paper's G (release's post-condition)
// already holds at the start.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "ilbert/error.hpp"
#include "ilbert_conditions/condition_learning.hpp"

using namespace ilbert;
using namespace ilbert::conditions;

namespace {

const std::vector<std::string> kFeatures{"fingers", "dis_hand_obj", "dis_obj_target",
                                         "dis_hand_other", "dis_other_target"};

double ease(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

// One demonstration: the object starts `start` from its target, the other
// object (never touched) lies `other` from the target.
Demonstration place_demo(int index, double start, double other) {
  std::mt19937_64 rng(static_cast<std::uint64_t>(index) + 7);
  std::normal_distribution<double> noise(0.0, 0.0005);
  const int n = 30;
  std::vector<std::array<double, 5>> rows;
  std::array<double, 5> v{0.100, 0.35, start, 0.35 + other, other};  // the hand open as at the end
  auto phase = [&](auto&& set) {
    const std::array<double, 5> from = v;
    for (int k = 0; k < n; ++k) {
      set(from, ease(static_cast<double>(k) / (n - 1)));
      rows.push_back(v);
    }
  };
  phase([&](auto& from, double s) {  // reach
    v[1] = from[1] * (1 - s);
    v[3] = from[3] + (other - from[3]) * s;
  });
  phase([&](auto& from, double s) { v[0] = from[0] + (0.04 - from[0]) * s; });  // grasp
  phase([&](auto& from, double s) {                                             // carry
    v[2] = from[2] * (1 - s);
    v[3] = from[3] + (0.2 - from[3]) * s;
  });
  phase([&](auto& from, double s) { v[0] = from[0] + (0.10 - from[0]) * s; });  // release
  Demonstration d;
  d.id = "d" + std::to_string(index);
  d.features.names = kFeatures;
  d.features.values.resize(static_cast<long>(rows.size()), 5);
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (int f = 0; f < 5; ++f)
      d.features.values(static_cast<long>(r), f) =
          std::abs(rows[r][f] + noise(rng));  // distances: never negative
  d.segments = {{"reach", 0, n - 1},
                {"grasp", n, 2 * n - 1},
                {"carry", 2 * n, 3 * n - 1},
                {"release", 3 * n, 4 * n - 1}};
  return d;
}

std::vector<Demonstration> place_demos() {
  return {place_demo(1, 0.30, 0.10), place_demo(2, 0.40, 0.25), place_demo(3, 0.35, 0.40)};
}

std::vector<FeatureParams> place_features() {
  const Range distance{0.0, std::numeric_limits<double>::infinity()};
  return {{"fingers", 0.005, std::nullopt, distance, true},
          {"dis_hand_obj", std::nullopt, std::nullopt, distance, true},
          {"dis_obj_target", std::nullopt, std::nullopt, distance, false},
          {"dis_hand_other", std::nullopt, std::nullopt, distance, true},
          {"dis_other_target", std::nullopt, std::nullopt, distance, false}};
}

LearnerParams params(GoalMode goal, PreFeatures pre) {
  LearnerParams p;
  p.goal = goal;
  p.pre_features = pre;
  return p;
}

bool has(const ConditionSet& set, int feature) { return find_condition(set, feature) != nullptr; }

}  // namespace

TEST_CASE("goal: last_action on a place task holds at the start and is an error naming it",
          "[conditions][goal]") {
  ConditionLearning l(params(GoalMode::LastAction, PreFeatures::All), place_features());
  try {
    l.learn(place_demos());
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.where().file == "d1");
    CHECK_THAT(e.message(),
               Catch::Contains("goal already holds at the start") && Catch::Contains("fingers = "));
    // The way out it names: the final state's G (not yet set here), or a
    // demonstration that moved nothing recorded again.
    CHECK_THAT(e.message(), Catch::Contains("use the learner's goal: final_state") &&
                                Catch::Contains("record it again"));
  }
  LearnerParams warn = params(GoalMode::LastAction, PreFeatures::All);
  warn.goal_at_start = GoalAtStart::Warn;
  ConditionLearning w(warn, place_features());
  const TaskModel m = w.learn(place_demos());
  CHECK(m.goal == m.find_action("release")->post);
  int at_start = 0;
  for (const auto& x : w.warnings())
    at_start += x.message.find("goal already holds") != std::string::npos;
  CHECK(at_start == 3);  // every demonstration
}

TEST_CASE("goal: final_state adds what the demonstrations consistently changed in the world",
          "[conditions][goal]") {
  ConditionLearning l(params(GoalMode::FinalState, PreFeatures::All), place_features());
  const TaskModel m = l.learn(place_demos());
  const Condition* placed = find_condition(m.goal, 2);
  REQUIRE(placed);
  CHECK(placed->range.lo < 0.005);
  CHECK(placed->range.hi < 0.05);
  CHECK(has(m.goal, 0));        // release's post-condition stays in G
  CHECK_FALSE(has(m.goal, 1));  // hand features are not the world's
  CHECK_FALSE(has(m.goal, 3));
  CHECK_FALSE(has(m.goal, 4));  // the other object never moved
}

TEST_CASE("pre_features: consistent leaves out what each occurrence starts differently",
          "[conditions][pre]") {
  ConditionLearning all(params(GoalMode::FinalState, PreFeatures::All), place_features());
  const TaskModel a = all.learn(place_demos());
  for (const auto& act : a.actions) CHECK(act.pre.size() == 5);  // F_pre(a) = F

  ConditionLearning sel(params(GoalMode::FinalState, PreFeatures::Consistent), place_features());
  const TaskModel s = sel.learn(place_demos());
  const ActionModel& reach = *s.find_action("reach");
  CHECK(has(reach.pre, 0));        // the hand starts open every time
  CHECK(has(reach.pre, 1));        // ... as far from the object
  CHECK_FALSE(has(reach.pre, 4));  // the untouched object lies anywhere
  CHECK_FALSE(has(reach.pre, 2));  // so does the object, before it is carried
  const ActionModel& carry = *s.find_action("carry");
  CHECK(has(carry.pre, 0));        // fingers closed on the object
  CHECK(has(carry.pre, 1));        // object in the hand
  CHECK_FALSE(has(carry.pre, 2));  // carry brings it to the target from anywhere
  CHECK(has(carry.post, 2));
  CHECK_FALSE(has(carry.pre, 4));
  // S(d) still knows every feature: C_pre(reach) and where d started.
  for (const Condition& c : reach.pre) CHECK(*find_condition(s.starts.front(), c.feature) == c);
  CHECK(s.starts.front().size() == 5);
  CHECK(find_condition(s.starts[1], 4)->range.contains(0.25));  // demo 2's other object
}

TEST_CASE("the replay check warns where every occurrence's trend leaves its own guard",
          "[conditions][replay]") {
  // dis_hand_other's valid range ends at 0.17 m: carry's values above it are
  // outliers, so its guard stops at 0.18 m (its post range and the overshoot
  // guard_range allows past it) while every demonstration's hand passes
  // 0.19 m on the way: a replay would be halted.
  auto features = place_features();
  features[3].valid = Range{0.0, 0.17};
  ConditionLearning l(params(GoalMode::FinalState, PreFeatures::All), features);
  l.learn(place_demos());
  bool found = false;
  for (const auto& w : l.warnings())
    found = found || (w.message.find("'carry'") != std::string::npos &&
                      w.message.find("'dis_hand_other'") != std::string::npos &&
                      w.message.find("by at least") != std::string::npos);
  CHECK(found);
  ConditionLearning clean(params(GoalMode::FinalState, PreFeatures::All), place_features());
  clean.learn(place_demos());
  for (const auto& w : clean.warnings())
    CHECK(w.message.find("leaves its guard") == std::string::npos);
}

namespace {

// The place demonstrations with the object's feature first: the features'
// order then fixes G's world condition before release's.
std::vector<Demonstration> world_first_columns(std::vector<Demonstration> demos) {
  const std::vector<int> order{2, 0, 1, 3, 4};
  for (auto& d : demos) {
    FeatureSeries s = d.features;
    for (std::size_t k = 0; k < order.size(); ++k) {
      s.names[k] = d.features.names[static_cast<std::size_t>(order[k])];
      s.values.col(static_cast<long>(k)) = d.features.values.col(order[k]);
    }
    d.features = std::move(s);
  }
  return demos;
}

std::vector<FeatureParams> world_first_features() {
  auto f = place_features();
  return {f[2], f[0], f[1], f[3], f[4]};
}

}  // namespace

TEST_CASE("goal_order: last_action_first fixes Alg. 1's G before what the final state adds",
          "[conditions][goal]") {
  const auto demos = world_first_columns(place_demos());
  LearnerParams p = params(GoalMode::FinalState, PreFeatures::All);
  ConditionLearning by_features(p, world_first_features());
  const TaskModel f = by_features.learn(demos);
  REQUIRE(f.goal.size() >= 2);
  CHECK(f.goal.front().feature == 0);  // the object's place: carry's, not release's
  p.goal_order = GoalOrder::LastActionFirst;
  ConditionLearning last_first(p, world_first_features());
  const TaskModel m = last_first.learn(demos);
  REQUIRE(m.goal.size() == f.goal.size());
  const ActionModel* release = m.find_action("release");
  REQUIRE(release);
  // Every condition of release's post-condition comes before the rest.
  bool rest = false;
  for (const Condition& c : m.goal) {
    const bool of_release = find_condition(release->post, c.feature) != nullptr;
    CHECK_FALSE((of_release && rest));
    rest = rest || !of_release;
  }
  CHECK(find_condition(release->post, m.goal.front().feature));
  CHECK(m.goal.back().feature == 0);
}

TEST_CASE(
    "consistent_min_tau: a grasp labelled from a few frames early gets no post-condition "
    "from the reach's last centimetre",
    "[conditions][post]") {
  // A classifier's boundary 5 frames into the reach: the grasp's occurrences
  // start with the hand about 8 mm from the object and end on it, every one.
  auto shifted = place_demos();
  for (auto& d : shifted) {
    d.segments[0].last -= 5;
    d.segments[1].first -= 5;
  }
  LearnerParams p = params(GoalMode::FinalState, PreFeatures::All);
  p.relevance = Relevance::PaperOrConsistent;
  const auto grasp_post = [&](const LearnerParams& q, const std::vector<Demonstration>& demos) {
    ConditionLearning l(q, place_features());
    const TaskModel m = l.learn(demos);
    std::vector<int> out;
    for (const Condition& c : m.find_action("grasp")->post) out.push_back(c.feature);
    return out;
  };
  // Without the tau floor the reach's end is a consistent change of the grasp.
  const auto loose = grasp_post(p, shifted);
  CHECK(std::find(loose.begin(), loose.end(), 1) != loose.end());
  p.consistent_min_tau = 1.0;
  const auto truth = grasp_post(p, place_demos());
  CHECK(truth == std::vector<int>{0});  // the fingers
  CHECK(grasp_post(p, shifted) == truth);
  p.consistent_min_tau = -1;
  CHECK_THROWS_AS(ConditionLearning(p, place_features()), InputError);
}
