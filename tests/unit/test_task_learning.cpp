// What the shipped tasks' 20-seed figures rest on (issue 12, docs/tasks.md):
// eq. 7's ranges reach beyond the demonstrated extremes by the measured
// noise; the consistent-change criterion sees a change the percentile cut
// hides; a role-free feature is pooled over a skill's bindings unless their
// ranges are apart; G of demonstrations in different orders; G in the order
// the first demonstration achieves it.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "ilbert_conditions/condition_learning.hpp"

using namespace ilbert;
using namespace ilbert::conditions;

namespace {

constexpr double kNoise = 0.0005;

// One column per feature, one row per frame; phases append rows.
struct DemoBuilder {
  std::vector<std::string> names;
  std::vector<double> v;
  std::vector<std::vector<double>> rows;
  std::vector<Segment> segments;
  std::mt19937_64 rng;
  DemoBuilder(std::vector<std::string> n, std::vector<double> start, std::uint64_t seed)
      : names(std::move(n)), v(std::move(start)), rng(seed) {}
  // `action` moves each feature in `to` linearly to its value over `frames`.
  void phase(const std::string& action, const std::vector<std::pair<int, double>>& to,
             int frames = 30, int move_frames = -1) {
    if (move_frames < 0) move_frames = frames;
    const std::vector<double> from = v;
    const int first = static_cast<int>(rows.size());
    for (int k = 0; k < frames; ++k) {
      const double s = std::min(1.0, static_cast<double>(k + 1) / move_frames);
      for (const auto& [f, x] : to)
        v[static_cast<std::size_t>(f)] =
            from[static_cast<std::size_t>(f)] + (x - from[static_cast<std::size_t>(f)]) * s;
      rows.push_back(v);
    }
    segments.push_back(Segment{action, first, static_cast<int>(rows.size()) - 1});
  }
  Demonstration build(const std::string& id) {
    std::normal_distribution<double> noise(0.0, kNoise);
    Demonstration d;
    d.id = id;
    d.features.names = names;
    d.features.values.resize(static_cast<long>(rows.size()), static_cast<long>(names.size()));
    for (std::size_t r = 0; r < rows.size(); ++r)
      for (std::size_t f = 0; f < names.size(); ++f)
        d.features.values(static_cast<long>(r), static_cast<long>(f)) = rows[r][f] + noise(rng);
    d.segments = segments;
    return d;
  }
};

std::vector<FeatureParams> distances(const std::vector<std::string>& names,
                                     const std::vector<bool>& hand) {
  const Range distance{0.0, std::numeric_limits<double>::infinity()};
  std::vector<FeatureParams> out;
  for (std::size_t f = 0; f < names.size(); ++f)
    out.push_back({names[f], 0.01, std::nullopt, distance, hand[f]});
  return out;
}

// A release: the fingers open, then the object drops 6 mm within three
// frames and lies still.
std::vector<Demonstration> release_demos() {
  std::vector<Demonstration> demos;
  for (int v = 0; v < 3; ++v) {
    DemoBuilder b({"fingers", "dis_z"}, {0.04, 0.2}, 40 + static_cast<std::uint64_t>(v));
    b.phase("carry", {{1, 0.056 + 0.001 * v}});
    b.phase("release", {{0, 0.14}, {1, 0.05}}, 30, 3);
    demos.push_back(b.build("d" + std::to_string(v + 1)));
  }
  return demos;
}

LearnerParams warn_params() {
  LearnerParams p;
  p.goal_at_start = GoalAtStart::Warn;
  p.relevance = Relevance::PaperOrConsistent;
  return p;
}

}  // namespace

TEST_CASE("eq. 7's ranges reach noise_margin measured deviations beyond the demonstrated extremes",
          "[conditions][margin]") {
  // The residual from a centred moving average finds the tracking noise of
  // a slow move (white noise: sqrt(14/15) of its deviation).
  DemoBuilder slow({"x"}, {0.0}, 7);
  slow.phase("move", {{0, 0.3}}, 300);
  CHECK(measured_noise({slow.build("slow")}, 0) == Approx(kNoise).epsilon(0.2));
  const auto demos = release_demos();
  const auto features = distances({"fingers", "dis_z"}, {true, false});
  LearnerParams exact = warn_params();
  exact.noise_margin = 0.0;
  const TaskModel m0 = ConditionLearning(exact, features).learn(demos);
  const TaskModel m2 = ConditionLearning(warn_params(), features).learn(demos);
  const Condition* open0 = find_condition(m0.find_action("release")->post, 0);
  const Condition* open2 = find_condition(m2.find_action("release")->post, 0);
  REQUIRE(open0);
  REQUIRE(open2);
  // The open hand's range below the samples' minimum by about 2 sigma: the
  // robot's noise-free 0.14 can lie there.
  CHECK(open2->range.lo < open0->range.lo - kNoise);
  CHECK(open2->range.lo > open0->range.lo - 4 * kNoise);
  CHECK(open2->range.contains(0.14));
}

TEST_CASE("a change the percentile cut hides is still a consistent change",
          "[conditions][relevance]") {
  // The drop is the occurrence's start, the top 5 % of its values, which the
  // outlier removal cuts: on the cut values start and end look alike.
  ConditionLearning l(warn_params(), distances({"fingers", "dis_z"}, {true, false}));
  const TaskModel m = l.learn(release_demos());
  const Condition* landed = find_condition(m.find_action("release")->post, 1);
  REQUIRE(landed);
  CHECK(landed->range.contains(0.05));
  CHECK_FALSE(landed->range.contains(0.056));
}

namespace {

// Two objects a and b, each reached, grasped (a 4 cm, b 6 cm wide), put at
// its place and dropped; demonstrations 1 and 3 do a first, 2 does b first.
const std::vector<std::string> kTwo{"fingers", "hand_a", "hand_b", "a_at", "b_at"};

Demonstration two_objects(int index, bool a_first) {
  DemoBuilder b(kTwo, {0.14, 0.3 + 0.02 * index, 0.35 + 0.01 * index, 0.5, 0.45},
                60 + static_cast<std::uint64_t>(index));
  auto handle = [&](const std::string& o, int hand, int at, double width) {
    // Each move is done after 20 of its 30 frames, as a hand comes to rest.
    b.phase("reach(object=" + o + ")", {{hand, 0.1}}, 30, 20);
    b.phase("grab(object=" + o + ")", {{0, width}}, 30, 20);
    b.phase("put(object=" + o + ")", {{at, 0.0}}, 30, 20);
    b.phase("drop(object=" + o + ")", {{0, 0.14}, {hand, 0.25}}, 30, 20);
  };
  if (a_first) {
    handle("a", 1, 3, 0.04);
    handle("b", 2, 4, 0.06);
  } else {
    handle("b", 2, 4, 0.06);
    handle("a", 1, 3, 0.04);
  }
  return b.build("d" + std::to_string(index));
}

TaskModel learn_two(GoalOrder order, bool b_first = false) {
  LearnerParams p = warn_params();
  p.goal_order = order;
  ConditionLearning l(p, distances(kTwo, {true, true, true, false, false}));
  std::vector<SkillBinding> skills;
  for (const char* skill : {"reach", "grab", "put", "drop"})
    for (const char* o : {"a", "b"})
      skills.push_back({std::string(skill) + "(object=" + o + ")", skill, {{"object", o}}});
  l.set_roles(skills, {{"hand_a", "hand_{object}", {{"object", "a"}}},
                       {"hand_b", "hand_{object}", {{"object", "b"}}},
                       {"a_at", "{object}_at", {{"object", "a"}}},
                       {"b_at", "{object}_at", {{"object", "b"}}}});
  return l.learn({two_objects(1, !b_first), two_objects(2, b_first), two_objects(3, true)});
}

}  // namespace

TEST_CASE("a role-free feature is one range over a skill's bindings unless theirs are apart",
          "[conditions][skills]") {
  const TaskModel m = learn_two(GoalOrder::Features);
  // The open hand before each reach: one state through noise, one range (a
  // start state S(d) then lies inside every binding's guard).
  const Condition* ra = find_condition(m.find_action("reach(object=a)")->pre, 0);
  const Condition* rb = find_condition(m.find_action("reach(object=b)")->pre, 0);
  REQUIRE(ra);
  REQUIRE(rb);
  CHECK(ra->range == rb->range);
  // The fingers closed on each object's width: apart, each its own.
  const Condition* ga = find_condition(m.find_action("grab(object=a)")->post, 0);
  const Condition* gb = find_condition(m.find_action("grab(object=b)")->post, 0);
  REQUIRE(ga);
  REQUIRE(gb);
  CHECK(ga->range.contains(0.04));
  CHECK(gb->range.contains(0.06));
  CHECK_FALSE(ga->range.overlaps(gb->range));
}

TEST_CASE("G of demonstrations in different orders is what all their last actions achieve",
          "[conditions][goal]") {
  const TaskModel m = learn_two(GoalOrder::Features);
  CHECK(find_condition(m.goal, 3));  // both objects at their places
  CHECK(find_condition(m.goal, 4));
  CHECK(find_condition(m.goal, 0));  // every demonstration ends with the hand open
  // drop(object=b) ends demonstrations 1 and 3, drop(object=a) demonstration
  // 2: neither hand distance is the task's.
  CHECK_FALSE(find_condition(m.goal, 1));
  CHECK_FALSE(find_condition(m.goal, 2));
}

TEST_CASE("goal_order demonstrated: G in the order the first demonstration achieves it",
          "[conditions][goal]") {
  const auto order = [](const TaskModel& m) {
    std::vector<int> out;
    for (const Condition& c : m.goal) out.push_back(c.feature);
    return out;
  };
  CHECK(order(learn_two(GoalOrder::Features)) == std::vector<int>{0, 3, 4});
  CHECK(order(learn_two(GoalOrder::WorldFirst)) == std::vector<int>{3, 4, 0});
  // a is put first (put(object=a), the 3rd action), then b, then the last
  // drop opens the hand; or b first when the first demonstration does b first.
  CHECK(order(learn_two(GoalOrder::Demonstrated)) == std::vector<int>{3, 4, 0});
  CHECK(order(learn_two(GoalOrder::Demonstrated, true)) == std::vector<int>{4, 3, 0});
  CHECK(order(learn_two(GoalOrder::WorldFirst, true)) == std::vector<int>{3, 4, 0});
}
