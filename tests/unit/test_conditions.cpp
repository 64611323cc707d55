// Algorithm 1 (paper §3.2.1): each step against hand-computed values, then
// the whole learner on hand-made and on synthetic trash demonstrations.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "ilbert/error.hpp"
#include "ilbert/features.hpp"
#include "ilbert_conditions/condition_learning.hpp"
#include "support/trash_features.hpp"
#include "support/trash_session.hpp"

using namespace ilbert;
using namespace ilbert::conditions;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
double below(double x) { return std::nextafter(x, -INFINITY); }
double above(double x) { return std::nextafter(x, INFINITY); }

const FeatureReport& feature_report(const ConditionLearning& l, const std::string& action,
                                    const std::string& feature) {
  for (const auto& a : l.report())
    if (a.action == action)
      for (const auto& f : a.features)
        if (f.feature == feature) return f;
  throw std::runtime_error("no report for " + action + "/" + feature);
}
}  // namespace

TEST_CASE("percentile interpolates linearly between closest ranks", "[conditions]") {
  CHECK(percentile({5, 1, 4, 2, 3}, 5) == Approx(1.2));
  CHECK(percentile({5, 1, 4, 2, 3}, 95) == Approx(4.8));
  CHECK(percentile({7}, 50) == 7);
  CHECK(percentile({1, 2}, 0) == 1);
  CHECK(percentile({1, 2}, 100) == 2);
  CHECK_THROWS_AS(percentile({}, 50), LogicError);
}

TEST_CASE("outlier removal: value constraints omega, then the 5th/95th percentile",
          "[conditions]") {
  // Pooled {1..5}: p5 = 1.2, p95 = 4.8, so 1 and 5 go; order is kept.
  auto kept = remove_outliers({{5, 1, 3}, {2, 4}}, std::nullopt, 5, 95);
  CHECK(kept == std::vector<Occurrence>{{3}, {2, 4}});
  // omega1/omega2 = [0, 2] and a missing value; percentiles off.
  kept = remove_outliers({{kNaN, 0.5, 1, 9}, {-1, 2}}, Range{0, 2}, 0, 100);
  CHECK(kept == std::vector<Occurrence>{{0.5, 1}, {2}});
  // omega is applied before the percentiles are computed: 100 would
  // otherwise move p95 far up and keep 4.
  kept = remove_outliers({{1, 2, 3, 4, 100}}, Range{0, 10}, 5, 95);
  CHECK(kept == std::vector<Occurrence>{{2, 3}});  // p5 = 1.15, p95 = 3.85 over {1,2,3,4}
}

TEST_CASE("m1 (eq. 3): mean |end - start| over occurrences, normalised", "[conditions]") {
  // |3 - 0| = 3 and |0.5 - 1| = 0.5: mean 1.75, over scale 2.
  CHECK(metric_m1({{0, 1, 2, 3}, {1, 1, 0.5}}, 2.0) == Approx(0.875));
  CHECK(metric_m1({{0, 1, 2, 3}, {}}, 1.0) == Approx(3.0));  // empty occurrences do not count
}

TEST_CASE("m2 (eq. 4): fraction of frames whose central difference exceeds the threshold",
          "[conditions]") {
  // R = 2 - 0 = 2. Central differences of A: 0.5, 1, 0.5; of B: 0, 0.
  const std::vector<Occurrence> occ{{0, 0, 1, 2, 2}, {2, 2, 2, 2}};
  // MeanRate: threshold R / mean steps = 2 / 3.5 = 0.571: A 1 of 3, B 0 of 2.
  CHECK(metric_m2(occ, M2Threshold::MeanRate, 0) == Approx((1.0 / 3 + 0) / 2));
  // RangeFraction 0.2: threshold 0.4: A 3 of 3.
  CHECK(metric_m2(occ, M2Threshold::RangeFraction, 0.2) == Approx(0.5));
  // Literal 1 / R = 0.5, strictly greater: A 1 of 3.
  CHECK(metric_m2(occ, M2Threshold::Literal, 0) == Approx(1.0 / 6));
  // A constant feature never changes.
  CHECK(metric_m2({{1, 1, 1, 1}}, M2Threshold::MeanRate, 0) == 0);
  CHECK(metric_m2({{1, 1, 1, 1}}, M2Threshold::Literal, 0) == 0);
}

TEST_CASE("m3 (eq. 5): population variance of the normalised end values", "[conditions]") {
  // Ends 3 and 0.5: mean 1.75, variance 1.5625; over scale 2: / 4.
  CHECK(metric_m3({{0, 3}, {1, 0.5}}, 1.0) == Approx(1.5625));
  CHECK(metric_m3({{0, 3}, {1, 0.5}}, 2.0) == Approx(0.390625));
}

TEST_CASE("eq. 6 uses strict inequalities with the paper's thresholds", "[conditions]") {
  LearnerParams p = testing::paper_params();
  CHECK(paper_relevant({0.5, 0.5, 0.1}, p));
  CHECK_FALSE(paper_relevant({0.33, 0.5, 0.1}, p));  // m1 must exceed 0.33
  CHECK_FALSE(paper_relevant({0.5, 0.2, 0.1}, p));   // m2 must exceed 0.2
  CHECK_FALSE(paper_relevant({0.5, 0.8, 0.1}, p));   // ... and stay below 0.8
  CHECK_FALSE(paper_relevant({0.5, 0.5, 0.2}, p));   // m3 must stay below 0.2
  p.m1_min = 0.1;
  CHECK(paper_relevant({0.2, 0.5, 0.1}, p));
}

TEST_CASE("eq. 7: post from the last delta values, pre from the rest", "[conditions]") {
  const std::vector<Occurrence> occ{{5, 4, 3, 2, 1}, {6, 5, 4}};
  CHECK(*pre_range(occ, 2) == Range{3, 6});   // {5,4,3} and {6}
  CHECK(*post_range(occ, 2) == Range{1, 5});  // {2,1} and {5,4}
  CHECK_FALSE(pre_range({{1, 2}}, 2).has_value());
  CHECK(*post_range({{1, 2}}, 3) == Range{1, 2});
}

TEST_CASE("non-overlap: pre is cut back to its larger part outside post", "[conditions]") {
  Range pre{3, 6}, post{1, 5};
  CHECK(separate(pre, post));
  CHECK(pre == Range{above(5), 6});
  CHECK(post == Range{1, 5});
  CHECK_FALSE(pre.overlaps(post));

  pre = {0, 10};  // post in the middle: the larger side (0..6) stays
  post = {6, 7};
  CHECK(separate(pre, post));
  CHECK(pre == Range{0, below(6)});

  pre = {2, 3};  // pre inside post: post is cut instead, keeping (3, 5]
  post = {1, 5};
  CHECK(separate(pre, post));
  CHECK(pre == Range{2, 3});
  CHECK(post == Range{above(3), 5});

  pre = {1, 2};
  post = {1, 2};
  CHECK_FALSE(separate(pre, post));

  pre = {0, 1};
  post = {2, 3};
  CHECK(separate(pre, post));
  CHECK(pre == Range{0, 1});
}

TEST_CASE("widening below tau grows away from the other range", "[conditions]") {
  const Range r{0.10, 0.105};
  CHECK(widen(r, 0.015, Range{0.2, 0.3}).lo == Approx(0.09));
  CHECK(widen(r, 0.015, Range{0.2, 0.3}).hi == 0.105);
  CHECK(widen(r, 0.015, Range{0.0, 0.05}).lo == 0.10);
  CHECK(widen(r, 0.015, Range{0.0, 0.05}).hi == Approx(0.115));
  CHECK(widen(r, 0.015, std::nullopt).lo == Approx(0.095));
  CHECK(widen(r, 0.015, std::nullopt).hi == Approx(0.11));
  CHECK(widen(Range{0, 0.02}, 0.015, std::nullopt) == Range{0, 0.02});
  CHECK(widen(r, 0.0, std::nullopt) == r);  // exempt feature
}

TEST_CASE("widening below tau stays inside the feature's domain", "[conditions][domain]") {
  const Range distances{0.0, INFINITY};
  // Symmetric widening of a distance near 0 would reach below 0: it grows upwards.
  const Range near0 = widen(Range{0.0002, 0.0004}, 0.015, std::nullopt, distances);
  CHECK(near0.lo == 0.0);
  CHECK(near0.hi == Approx(0.015));
  CHECK(widen(Range{0.0002, 0.0004}, 0.015, std::nullopt).lo < 0);  // without the domain
  // Growing downwards (the other range is above), but not into it.
  const Range below_other = widen(Range{0.001, 0.003}, 0.015, Range{0.01, 0.02}, distances);
  CHECK(below_other == Range{0.0, 0.003});
  CHECK(widen(Range{0.001, 0.003}, 0.015, Range{0.05, 0.06}, distances) == Range{0.0, 0.015});
  // Bounded above too (containment).
  const Range inside = widen(Range{1.0, 1.0}, 0.015, std::nullopt, Range{0.0, 1.0});
  CHECK(inside.lo == Approx(0.985));
  CHECK(inside.hi == 1.0);
  // A domain narrower than tau: the whole domain.
  CHECK(widen(Range{0.4, 0.4}, 2.0, std::nullopt, Range{0.0, 1.0}) == Range{0.0, 1.0});
  // Wider than tau already (a margin took it below 0): cut at the domain.
  CHECK(widen(Range{-0.005, 0.012}, 0.015, std::nullopt, Range{0.0, 1.0}) == Range{0.0, 0.012});
}

TEST_CASE("tau(f): pipeline override, then the exempt list (finger distance), then tau",
          "[conditions]") {
  ConditionLearning l(testing::paper_params(),
                      {FeatureParams{"dis_hand_trash", 0.03, std::nullopt}});
  CHECK(l.tau_for("dis_hand_trash") == 0.03);
  CHECK(l.tau_for("dis_fingers") == 0.0);
  CHECK(l.tau_for("dis_xy_trash_trashcan") == 0.015);
}

TEST_CASE("consistent change (extension): start and end clusters apart", "[conditions]") {
  // Starts (means of the first 2) 1 and 1.1, ends 0.8 and 0.7: apart, the
  // means differ by 0.3.
  CHECK(consistent_change({{1, 1, 1, 0.9, 0.8, 0.8}, {1.1, 1.1, 0.7, 0.7}}, 2, 1.0, 0.05));
  CHECK_FALSE(consistent_change({{1, 1, 1, 0.9, 0.8, 0.8}, {1.1, 1.1, 0.7, 0.7}}, 2, 1.0, 0.5));
  // Same clusters: noise, no change.
  CHECK_FALSE(consistent_change({{1, 0.8, 0.8, 1}, {0.8, 1, 1, 0.8}}, 2, 1.0, 0.05));
  // Overlapping clusters: one occurrence goes up, one down.
  CHECK_FALSE(consistent_change({{0, 0, 1, 1}, {1, 1, 0, 0}}, 2, 1.0, 0.05));
}

namespace {
// Two demonstrations of: open (f0: 0 -> 1), then push (f1: 0.3 -> 0.9).
std::vector<Demonstration> open_push_demos() {
  Demonstration d;
  d.id = "hand";
  d.features.names = {"f0", "f1"};
  d.features.values.resize(12, 2);
  const double f0[] = {0, 0, 0.5, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  const double f1[] = {0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.6, 0.9, 0.9, 0.9};
  for (int r = 0; r < 12; ++r) {
    d.features.values(r, 0) = f0[r];
    d.features.values(r, 1) = f1[r];
  }
  d.segments = {{"open", 0, 5}, {"push", 6, 11}};
  Demonstration e = d;
  e.id = "hand2";
  return {d, e};
}
}  // namespace

TEST_CASE("Algorithm 1 end to end on hand-made demonstrations", "[conditions]") {
  LearnerParams p = testing::paper_params();
  p.delta = 2;
  p.percentile_low = 0;  // the percentile step is tested above; keep the values exact here
  p.percentile_high = 100;
  ConditionLearning l(p);
  TaskModel m = l.learn(open_push_demos());
  REQUIRE(m.actions.size() == 2);
  const ActionModel& open = m.actions[0];
  const ActionModel& push = m.actions[1];
  // open, f0: m1 = 1 (scale 1), m2: threshold 1/5, diffs .25 .5 .25 0 -> 3/4.
  const auto& r = feature_report(l, "open", "f0");
  CHECK(r.metrics.m1 == Approx(1.0));
  CHECK(r.metrics.m2 == Approx(0.75));
  CHECK(r.metrics.m3 == Approx(0.0));
  CHECK(r.relevant);
  CHECK_FALSE(feature_report(l, "open", "f1").relevant);
  // open: pre f0 [0, 1) (cut below post), post f0 [1, 1] widened upwards to tau.
  REQUIRE(open.post.size() == 1);
  CHECK(open.post[0].feature == 0);
  CHECK(open.post[0].range.lo == 1.0);
  CHECK(open.post[0].range.hi == Approx(1.015));
  CHECK(find_condition(open.pre, 0)->range == Range{0, below(1.0)});
  CHECK(find_condition(open.pre, 1)->range.lo == Approx(0.2925));  // 0.3 widened symmetrically
  CHECK(find_condition(open.pre, 1)->range.hi == Approx(0.3075));
  // push: post f1 [0.9, 0.915]; pre f1 = [0.3, 0.9) widened by open's pre
  // (open does not change f1); pre f0 = [0.9925, 1.0075] hull open's post.
  REQUIRE(push.post.size() == 1);
  CHECK(push.post[0].feature == 1);
  CHECK(push.post[0].range.lo == 0.9);
  CHECK(find_condition(push.pre, 1)->range.lo == Approx(0.2925));
  CHECK(find_condition(push.pre, 1)->range.hi == below(0.9));
  CHECK(find_condition(push.pre, 0)->range.lo == Approx(0.9925));
  CHECK(find_condition(push.pre, 0)->range.hi == Approx(1.015));
  // S(d) = pre(open) for both demos; G = post(push).
  REQUIRE(m.starts.size() == 2);
  CHECK(m.starts[0] == open.pre);
  CHECK(m.goal == push.post);
  CHECK(m.sequences[0] == std::vector<std::string>{"open", "push"});

  SECTION("the literal adjacency scope only widens features of F_post(next)") {
    p.adapt_scope = AdaptScope::NextPost;
    TaskModel lit = ConditionLearning(p).learn(open_push_demos());
    CHECK(find_condition(lit.actions[1].pre, 0)->range.hi == Approx(1.0075));  // not widened
    CHECK(find_condition(lit.actions[1].pre, 1)->range.lo == Approx(0.2925));  // widened
  }
  SECTION("adapt_adjacent re-fits after a refinement changed a post-condition") {
    m.actions[0].post[0].range.hi = 1.2;
    l.adapt_adjacent(m);
    CHECK(find_condition(m.actions[1].pre, 0)->range.hi == 1.2);
  }
}

TEST_CASE("the learner rejects unusable demonstrations", "[conditions]") {
  ConditionLearning l(testing::paper_params());
  CHECK_THROWS_AS(l.learn({}), InputError);
  auto demos = open_push_demos();
  demos[1].features.names = {"f0", "other"};
  CHECK_THROWS_WITH(l.learn(demos), Catch::Contains("hand2") && Catch::Contains("features"));
  demos = open_push_demos();
  demos[0].segments.back().last = 40;
  CHECK_THROWS_WITH(l.learn(demos), Catch::Contains("outside"));
  demos = open_push_demos();
  demos[0].segments = {{"Nothing", 0, 11}};
  CHECK_THROWS_WITH(l.learn(demos), Catch::Contains("no action"));
  LearnerParams bad = testing::paper_params();
  bad.delta = 0;
  CHECK_THROWS_AS(ConditionLearning(bad), InputError);
}

TEST_CASE("trash task: each action's post-conditions are the features it changes (Fig. 5)",
          "[conditions]") {
  ConditionLearning l(testing::paper_params());
  TaskModel m = l.learn(testing::make_trash_demos(3, 100));
  auto posts = [&](const std::string& a) {
    std::vector<std::string> names;
    for (const auto& c : m.find_action(a)->post) names.push_back(m.features[c.feature]);
    return names;
  };
  REQUIRE(m.actions.size() == 4);  // "nothing" segments are not actions
  // Paper §4.3.2: "during the Move-to-Trash action, the distance between
  // hand and trash and hand and lid decreases".
  CHECK(posts("move_to_trash") == std::vector<std::string>{"dis_hand_trash", "dis_hand_lid"});
  CHECK(posts("grasp_trash") == std::vector<std::string>{"dis_fingers"});
  CHECK(posts("move_to_trashcan") ==
        std::vector<std::string>{"dis_xy_trash_trashcan", "dis_z_trash_trashcan", "dis_hand_lid"});
  CHECK(posts("release_trash") ==
        std::vector<std::string>{"dis_z_trash_trashcan", "dis_hand_trash", "dis_fingers"});
  for (const auto& a : m.actions) {
    CHECK(a.pre.size() == 6);  // F_pre(a) = F
    for (const auto& post : a.post) {
      const Condition* pre = find_condition(a.pre, post.feature);
      REQUIRE(pre);
      // Non-overlap holds before the adjacency step; afterwards only the
      // actions whose predecessor does not change the feature keep it.
      if (a.name == "move_to_trash") CHECK_FALSE(pre->range.overlaps(post.range));
      if (m.features[post.feature] != "dis_fingers")
        CHECK(post.range.width() >= 0.015 - 1e-12);  // tau
    }
  }
  // Adjacency: what grasp leaves behind fits move_to_trashcan's pre.
  const Condition* closed = find_condition(m.find_action("grasp_trash")->post, 4);
  const Condition* need = find_condition(m.find_action("move_to_trashcan")->pre, 4);
  CHECK(closed->range.lo >= need->range.lo);
  CHECK(closed->range.hi <= need->range.hi);
  CHECK(m.goal == m.find_action("release_trash")->post);
  CHECK(m.starts.size() == 3);
}

TEST_CASE("extension: a fast finger closure is missed by eq. 6 but not by the cluster criterion",
          "[conditions][extension]") {
  // Paper §4.3.2: for 5 of 20 participants dis_fingers was not found as a
  // post-condition of grasp_trash. Our cohort: 20 participants whose fingers
  // close within 2..11 frames of a 40-frame grasp.
  int paper_found = 0, extension_found = 0, false_static = 0;
  for (int p = 0; p < 20; ++p) {
    testing::TrashDemoStyle style;
    style.grasp_frames = 40;
    style.close_frames = 2 + p % 10;
    const auto demos = testing::make_trash_demos(3, 1000 + 10 * p, style);
    ConditionLearning paper(testing::paper_params());
    paper.learn(demos);
    LearnerParams ext_params = testing::paper_params();
    ext_params.relevance = Relevance::PaperOrConsistent;
    ConditionLearning ext(ext_params);
    ext.learn(demos);
    paper_found += feature_report(paper, "grasp_trash", "dis_fingers").relevant ? 1 : 0;
    extension_found += feature_report(ext, "grasp_trash", "dis_fingers").relevant ? 1 : 0;
    for (const auto& a : testing::trash_action_names())
      false_static += feature_report(ext, a, "dis_xy_trashcan_lid").relevant ? 1 : 0;
  }
  INFO("paper " << paper_found << "/20, extension " << extension_found << "/20");
  CHECK(paper_found < 20);  // the paper's criterion misses the fast closures ...
  CHECK(paper_found >= 10);
  CHECK(extension_found == 20);  // ... the extension finds all of them
  CHECK(false_static == 0);      // and never picks the feature no action changes
}
