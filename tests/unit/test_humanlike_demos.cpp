// The humanlike demonstrators (issue 13): a cohort drawn per seed from the
// distributions of humanlike.yaml, a hand that is not the robot's
// primitives, honest labels for missing and extra actions, camera-like
// tracking, and the trash pipeline learning from them.
#include <catch2/catch.hpp>
#include <set>

#include "ilbert/features.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert/session.hpp"
#include "support/test_util.hpp"
#include "tabletop_common/demonstrator.hpp"

using namespace ilbert;
using namespace ilbert::tabletop;

namespace {

const std::string kTrackingOff =
    "tracking: {hand: {jitter: 0, drift: 0, dropout_rate: 0, outlier_rate: 0}, "
    "object: {jitter: 0, drift: 0, dropout_rate: 0, outlier_rate: 0, blur_loss: 0, "
    "occluded_misdetection: 0}}";
const std::string kNoTracking = "{humanlike: {" + kTrackingOff + "}}";

struct Rig {
  Pipeline pipeline;
  std::shared_ptr<const SceneModel> model;
  SyntheticDemos demos;

  explicit Rig(const std::string& params = "{}",
               const std::string& file = "pipelines/trash_disposal.yaml")
      : pipeline(load_pipeline(test::source_dir() / file, nullptr)),
        model(SceneModel::from_world(World::load(pipeline.world))) {
    demos.configure_with(merge_yaml(pipeline.stage("demos")->params, YAML::Load(params)), model,
                         pipeline, SourceLocation{pipeline.file.string(), 1, 1});
  }
  DemoRequest request(std::uint64_t seed, int participants) const {
    DemoRequest r;
    r.participants = participants;
    r.demos_per_participant = 3;
    r.seed = seed;
    r.profile = "humanlike";
    return r;
  }
  std::vector<Recording> cohort(const DemoRequest& r) const {
    std::vector<Recording> out;
    for (const auto& plan : demos.plan_cohort(r))
      out.push_back(demos.record(plan, SyntheticDemos::demo_seed(r.seed, plan)));
    return out;
  }
};

std::string csv_of(const Recording& r) {
  std::string s;
  for (int f = 0; f < r.poses->frames(); ++f)
    for (int e = 0; e < static_cast<int>(r.poses->entities.size()); ++e) {
      const Pose& p = r.poses->pose(f, e);
      for (int k = 0; k < 3; ++k) s += std::to_string(p.position[k]) + ",";
    }
  for (const auto& seg : *r.labels)
    s += seg.action + std::to_string(seg.first) + "-" + std::to_string(seg.last) + ";";
  return s;
}

int entity(const Recording& r, const std::string& name) {
  const auto& e = r.poses->entities;
  return static_cast<int>(std::find(e.begin(), e.end(), name) - e.begin());
}
Eigen::Vector3d at(const Recording& r, int frame, const std::string& name) {
  return r.poses->pose(frame, entity(r, name)).position;
}
Eigen::Vector3d pinch(const Recording& r, int frame) {
  return (at(r, frame, "hand.thumb") + at(r, frame, "hand.index")) / 2.0;
}
double fingers(const Recording& r, int frame) {
  return (at(r, frame, "hand.thumb") - at(r, frame, "hand.index")).norm();
}

}  // namespace

TEST_CASE("a humanlike cohort is the same for a seed and another for another seed",
          "[demos][humanlike]") {
  Rig rig;
  const auto a = rig.cohort(rig.request(11, 2));
  const auto b = rig.cohort(rig.request(11, 2));
  const auto c = rig.cohort(rig.request(12, 2));
  REQUIRE(a.size() == 6);
  for (std::size_t k = 0; k < a.size(); ++k) {
    CHECK(csv_of(a[k]) == csv_of(b[k]));
    CHECK(csv_of(a[k]) != csv_of(c[k]));
    CHECK(a[k].meta.profile == "humanlike");
  }
  // The participants themselves differ: their drawn styles.
  const auto p11 = rig.demos.plan_cohort(rig.request(11, 2));
  const auto p12 = rig.demos.plan_cohort(rig.request(12, 2));
  CHECK(p11[0].profile.speed != p12[0].profile.speed);
  CHECK(p11[0].profile.style.grasp_height != p12[0].profile.style.grasp_height);
  CHECK(p11[0].profile.speed != p11[3].profile.speed);  // participants 1 and 2
  CHECK(p11[0].profile.speed == p11[1].profile.speed);  // one participant, three demos
  CHECK(p11[0].profile.motion == "humanlike");

  // A custom profile can name the motion: the humanlike hand, the style's defaults.
  Rig custom("{profiles: {steady: {motion: humanlike, speed: 0.3}}}");
  auto r = custom.request(11, 1);
  r.profile = "steady";
  const auto steady = custom.cohort(r);
  CHECK(steady[0].meta.profile == "steady");
  CHECK(action_sequence(*steady[0].labels).size() == 4);
  CHECK(csv_of(steady[0]) != csv_of(custom.cohort([&] {
          auto c = r;
          c.profile = "careful";
          return c;
        }())[0]));
}

TEST_CASE("humanlike traits are drawn at the rates humanlike.yaml declares", "[demos][humanlike]") {
  Rig rig;
  // 10 cohorts of 20 participants: 200 draws, so a rate's sd is <= 0.035.
  int n = 0, robot_like = 0, marginal = 0, regrasp = 0, above = 0, lost = 0, stratified = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const auto plans = rig.demos.plan_cohort(rig.request(seed, 20));
    for (std::size_t k = 0; k < plans.size(); k += 3) {
      const Profile& p = plans[k].profile;
      ++n;
      robot_like += p.style.robot_like;
      marginal += p.style.marginal_opening;
      regrasp += p.style.regrasp_rate > 0;
      above += p.start_above_first_target;
      lost += p.style.hand_lost_at_start;
      stratified += p.placement == "stratified";
      CHECK(p.speed >= 0.12);
      CHECK(p.speed <= 0.35);
    }
  }
  REQUIRE(n == 200);
  CHECK(robot_like / 200.0 == Approx(0.4545).margin(0.1));
  CHECK(marginal / 200.0 == Approx(0.25).margin(0.1));
  CHECK(regrasp / 200.0 == Approx(0.3).margin(0.1));
  CHECK(stratified / 200.0 == Approx(0.3).margin(0.1));
  CHECK(above / 200.0 == Approx(0.05).margin(0.05));
  CHECK(lost / 200.0 == Approx(0.05).margin(0.05));
  CHECK(above > 0);

  // The rates are data: a pipeline's override changes them.
  Rig all("{humanlike: {participant: {robot_like: {chance: 1}, regrasp_rate: 0.5}}}");
  for (const auto& p : all.demos.plan_cohort(all.request(3, 5))) {
    CHECK(p.profile.style.robot_like);
    CHECK(p.profile.style.regrasp_rate == 0.5);
  }
}

TEST_CASE("a humanlike demonstration is labelled as what the hand did", "[demos][humanlike]") {
  Rig rig(kNoTracking);
  const auto recs = rig.cohort(rig.request(21, 4));
  const Eigen::Vector3d can = rig.model->objects()[rig.model->index("trashcan")].initial.position;
  const double held = rig.model->objects()[rig.model->index("trash")].grasp_width + 0.01;
  std::set<double> grasp_heights, release_heights;
  for (const auto& r : recs) {
    INFO(r.id());
    const Segmentation& s = *r.labels;
    for (std::size_t k = 1; k < s.size(); ++k) CHECK(s[k].first == s[k - 1].last + 1);
    const auto seq = action_sequence(s);
    if (seq.front() != "move_to_trash") continue;  // a participant who starts above it
    REQUIRE(seq == std::vector<std::string>{"move_to_trash", "grasp_trash", "move_to_trashcan",
                                            "release_trash"});
    // Move-to-Trash: the trash lies still, the hand ends at it, open.
    CHECK((at(r, s[0].last, "trash") - at(r, 0, "trash")).norm() < 1e-6);
    CHECK((pinch(r, s[0].last) - at(r, s[0].last, "trash")).norm() < 0.06);
    CHECK(fingers(r, s[0].last) > held + 0.005);
    // Grasp-Trash: closed on it at its end, the trash not yet carried.
    CHECK(fingers(r, s[1].last) == Approx(held).margin(1e-6));
    CHECK((at(r, s[1].last, "trash") - at(r, 0, "trash")).norm() < 0.01);
    // Move-to-Trashcan: carried over the can, still held.
    const Eigen::Vector3d over = at(r, s[2].last, "trash");
    CHECK((over - can).head<2>().norm() < 0.08);
    CHECK(over.z() > 0.28);
    CHECK(fingers(r, s[2].last) == Approx(held).margin(1e-6));
    // Release-Trash: open, the trash at rest in the can.
    CHECK(fingers(r, s[3].last) > held + 0.005);
    CHECK(at(r, s[3].last, "trash").z() < 0.15);
    grasp_heights.insert(pinch(r, s[1].last).z() - at(r, s[1].last, "trash").z());
    release_heights.insert(over.z());
  }
  // Where a person grasps and releases varies, unlike the robot's fixed
  // primitive goals (2 cm above the trash's centre; 35 cm above the can).
  REQUIRE(grasp_heights.size() >= 6);
  CHECK(*grasp_heights.rbegin() - *grasp_heights.begin() > 0.02);
  CHECK(*release_heights.rbegin() - *release_heights.begin() > 0.03);
}

TEST_CASE("a release lets go even where the hand then opens only a little for a narrower object",
          "[demos][humanlike]") {
  // Every participant opens only a little beyond the next object. Block C is
  // narrower than block B: opened for C, B's release would keep B between
  // the fingers, and the recording would carry B to C instead of stacking it.
  Rig rig(
      "{humanlike: {participant: {marginal_opening: true, missed_grasp_rate: 0, "
      "start_above_first_target: false}, " +
          kTrackingOff + "}}",
      "pipelines/tower.yaml");
  const double b_width = rig.model->objects()[rig.model->index("block_b")].grasp_width;
  for (const auto& r : rig.cohort(rig.request(3, 2))) {
    INFO(r.id());
    const Segmentation& s = *r.labels;
    const auto release =
        std::find_if(s.begin(), s.end(), [](const Segment& g) { return g.action == "release_b"; });
    REQUIRE(release != s.end());
    REQUIRE(release + 1 != s.end());
    // Opened past B, and B stays where it was released (on A) while the hand
    // goes on to C.
    CHECK(fingers(r, release->last) > b_width + 0.005);
    const Segment& next = *(release + 1);
    CHECK((at(r, next.last, "block_b") - at(r, release->last, "block_b")).norm() < 0.01);
    CHECK(std::abs(at(r, next.last, "block_b").z() - at(r, next.last, "block_a").z()) < 0.08);
  }
}

TEST_CASE("missing and extra actions are absent from or present in the labels",
          "[demos][humanlike]") {
  // Every participant misses the first grasp: the failed grasp and the reach
  // again are extra actions, labelled as what they are.
  Rig missed("{humanlike: {participant: {missed_grasp_rate: 1, start_above_first_target: false}, " +
             kTrackingOff + "}}");
  for (const auto& r : missed.cohort(missed.request(5, 1))) {
    const Segmentation& s = *r.labels;
    REQUIRE(action_sequence(s) == std::vector<std::string>{"move_to_trash", "grasp_trash",
                                                           "move_to_trash", "grasp_trash",
                                                           "move_to_trashcan", "release_trash"});
    // The first grasp closed on nothing: the trash did not move, the fingers shut.
    CHECK((at(r, s[1].last, "trash") - at(r, 0, "trash")).norm() < 1e-6);
    double closest = 1.0;
    for (int f = s[1].first; f <= s[1].last; ++f) closest = std::min(closest, fingers(r, f));
    CHECK(closest < 0.02);  // shut on nothing (the trash is 4.5 cm wide)
  }
  // A hand that starts above the trash: Move-to-Trash is not shown (§4.3.1).
  Rig above("{humanlike: {participant: {start_above_first_target: true}}}");
  for (const auto& r : above.cohort(above.request(5, 1)))
    CHECK(action_sequence(*r.labels) ==
          std::vector<std::string>{"grasp_trash", "move_to_trashcan", "release_trash"});
  // A hand that starts above the trash and misses: no reach to show again,
  // the hand homes in on the trash anew and the second grasp holds it (it
  // used to close on the same empty spot and carry nothing).
  Rig above_missed(
      "{humanlike: {participant: {missed_grasp_rate: 1, "
      "start_above_first_target: true}, " +
      kTrackingOff + "}}");
  const Eigen::Vector3d can =
      above_missed.model->objects()[above_missed.model->index("trashcan")].initial.position;
  // (A hand that starts with the trash already between its fingers closes
  // on it at once: no miss. The others miss.)
  int missed_from_above = 0;
  for (const auto& r : above_missed.cohort(above_missed.request(5, 6))) {
    const Segmentation& s = *r.labels;
    INFO(r.id());
    CHECK((at(r, s.back().last, "trash") - can).head<2>().norm() < 0.08);  // in the can
    if (action_sequence(s).front() != "grasp_trash" || s[1].action != "grasp_trash") continue;
    ++missed_from_above;
    CHECK((at(r, s[0].last, "trash") - at(r, 0, "trash")).norm() < 1e-6);  // missed
  }
  CHECK(missed_from_above > 0);
  // A re-grasp stays one Grasp-Trash: the fingers open again within it.
  Rig regrasp(
      "{humanlike: {participant: {regrasp_rate: 1, start_above_first_target: false, "
      "missed_grasp_rate: 0}}}");
  for (const auto& r : regrasp.cohort(regrasp.request(5, 1))) {
    const Segmentation& s = *r.labels;
    REQUIRE(s.size() == 4);
    double closed = 1.0, reopened = 0.0;
    for (int f = s[1].first; f <= s[1].last; ++f) {
      if (!r.poses->pose(f, entity(r, "hand.thumb")).valid()) continue;
      closed = std::min(closed, fingers(r, f));
      if (closed < 0.06) reopened = std::max(reopened, fingers(r, f) - closed);
    }
    CHECK(reopened > 0.015);
  }
}

TEST_CASE("camera-like tracking: the hand lost at the start, the trash misdetected in the can",
          "[demos][humanlike]") {
  Rig rig(
      "{humanlike: {participant: {hand_lost_at_start: true, hand_lost_s: 2}, "
      "tracking: {object: {occluded_misdetection: 1}}}}");
  const auto recs = rig.cohort(rig.request(8, 1));
  Rig clean(kNoTracking);
  const auto truth = clean.cohort(clean.request(8, 1));
  for (std::size_t k = 0; k < recs.size(); ++k) {
    const Recording& r = recs[k];
    const int wrist = entity(r, "hand.wrist");
    for (int f = 0; f < 60; ++f) CHECK_FALSE(r.poses->pose(f, wrist).valid());
    // Inside the can the trash is reported centimetres off where it lies.
    const int last = r.poses->frames() - 1;
    CHECK((at(r, last, "trash") - at(truth[k], last, "trash")).norm() > 0.03);
    // Elsewhere the noise is millimetres.
    CHECK((at(r, 70, "trashcan") - at(truth[k], 70, "trashcan")).norm() < 0.02);
  }
}

TEST_CASE("the humanlike cohort's distributions are checked, with the place of the mistake",
          "[demos][humanlike]") {
  auto error_of = [](const std::string& params) {
    try {
      Rig rig(params);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(error_of("{humanlike: {participant: {speed: {uniform: [0.3, 0.1]}}}}"),
             Catch::Contains("trash_disposal.yaml") && Catch::Contains("expected a <= b"));
  CHECK_THAT(error_of("{humanlike: {participant: {sped: 0.2}}}"),
             Catch::Contains("unknown profile trait 'sped'"));
  CHECK_THAT(error_of("{humanlike: {participant: {placement: {choice: {random: 0.5}}}}}"),
             Catch::Contains("sum to 1"));
  CHECK_THAT(error_of("{humanlike: {participant: {placement: {choice: {everywhere: 1}}}}}"),
             Catch::Contains("'everywhere' is not a valid value"));
  CHECK_THAT(error_of("{humanlike: {participant: {robot_like: {chance: 2}}}}"),
             Catch::Contains("chance must be in [0, 1]"));
  CHECK_THAT(error_of("{humanlike: {tracking: {hand: {jiter: 0}}}}"),
             Catch::Contains("unknown key 'tracking.hand.jiter'"));
  CHECK_THAT(error_of("{humanlike: {participnt: {}}}"),
             Catch::Contains("unknown key 'humanlike.participnt'"));
}

TEST_CASE("the trash pipeline extracts, segments and learns from humanlike demonstrations",
          "[demos][humanlike][end_to_end]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(
      load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", registry.get()),
      *registry, quiet);
  test::TempDir dir("humanlike_learn");
  DemoRequest req;
  req.out_dir = dir.path();
  req.demos_per_participant = 3;
  req.seed = 1;
  req.profile = "humanlike";
  const auto recordings = session.make_demos(req);
  REQUIRE(recordings.size() == 3);
  const auto demos = session.prepare_all(recordings);
  REQUIRE(demos.size() == 3);
  const LearnedModel m = session.learn(demos);
  CHECK(m.model.sequences.size() == 3);
  for (const char* a : {"move_to_trash", "grasp_trash", "move_to_trashcan", "release_trash"})
    CHECK(m.model.find_action(a) != nullptr);
  CHECK(m.tree.size() > 4);
}
