// synthetic_demos: reproducible cohorts, labelled tracks in the recording
// format, the profiles' traits, and features that match the robot's.
#include <catch2/catch.hpp>
#include <fstream>
#include <set>

#include "ilbert/features.hpp"
#include "ilbert/geometry.hpp"
#include "ilbert/pipeline.hpp"
#include "support/test_util.hpp"
#include "tabletop_common/demonstrator.hpp"
#include "tabletop_common/sim_backend.hpp"

using namespace ilbert;
using namespace ilbert::tabletop;

namespace {

struct DemoRig {
  Pipeline pipeline;
  World world;
  std::shared_ptr<const SceneModel> model;
  SyntheticDemos demos;

  explicit DemoRig(const std::string& params = "{}") {
    pipeline = load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", nullptr);
    world = World::load(pipeline.world);
    model = SceneModel::from_world(world);
    // The pipeline's demos params (its sequences and profiles), then the test's.
    demos.configure_with(merge_yaml(pipeline.stage("demos")->params, YAML::Load(params)), model,
                         pipeline, SourceLocation{pipeline.file.string(), 1, 1});
  }
  DemoRequest request(std::uint64_t seed, int participants = 1, const std::string& profile = "") {
    DemoRequest r;
    r.participants = participants;
    r.demos_per_participant = 3;
    r.seed = seed;
    r.profile = profile;
    return r;
  }
  std::vector<Recording> cohort(const DemoRequest& r) {
    std::vector<Recording> out;
    for (const auto& plan : demos.plan_cohort(r))
      out.push_back(demos.record(plan, SyntheticDemos::demo_seed(r.seed, plan)));
    return out;
  }
};

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::vector<std::string> actions_of(const Recording& r) { return action_sequence(*r.labels); }

Eigen::Vector3d first_valid(const PoseTrack& t, int entity) {
  for (int f = 0; f < t.frames(); ++f)
    if (t.pose(f, entity).valid()) return t.pose(f, entity).position;
  return Eigen::Vector3d::Constant(std::nan(""));
}

}  // namespace

TEST_CASE("a cohort is reproducible bit for bit from its seed", "[demos][determinism]") {
  DemoRig rig;
  test::TempDir a("demos_a"), b("demos_b"), c("demos_c");
  NoProgress quiet;
  auto request = rig.request(42, 2);
  request.out_dir = a.path();
  const auto first = rig.demos.produce(request, quiet);
  request.out_dir = b.path();
  const auto second = rig.demos.produce(request, quiet);
  REQUIRE(first.size() == 6);
  REQUIRE(second.size() == 6);
  for (std::size_t k = 0; k < first.size(); ++k) {
    CHECK(first[k].filename() == second[k].filename());
    for (const char* file : {"meta.yaml", "poses.csv", "labels.csv"})
      CHECK(read(first[k] / file) == read(second[k] / file));
  }
  request.seed = 43;
  request.out_dir = c.path();
  const auto other = rig.demos.produce(request, quiet);
  CHECK(read(first[0] / "poses.csv") != read(other[0] / "poses.csv"));
  CHECK(first[0].filename() == "p01_d1");
  CHECK(first[5].filename() == "p02_d3");
}

TEST_CASE("demonstrations are labelled pose tracks at 30 fps in the recording format", "[demos]") {
  DemoRig rig;
  test::TempDir dir("demos_format");
  NoProgress quiet;
  auto request = rig.request(5);
  request.out_dir = dir.path();
  const auto paths = rig.demos.produce(request, quiet);
  const Recording rec = Recording::load(paths.front());
  CHECK(rec.meta.task == "trash_disposal");
  CHECK(rec.meta.participant == "p01");
  CHECK(rec.meta.fps == 30.0);
  CHECK(rec.meta.profile == "careful");
  REQUIRE(rec.poses);
  REQUIRE(rec.labels);
  CHECK(rec.poses->entities == std::vector<std::string>{"trash", "trashcan", "lid", "hand.wrist",
                                                        "hand.thumb", "hand.index"});
  CHECK(actions_of(rec) == std::vector<std::string>{"move_to_trash", "grasp_trash",
                                                    "move_to_trashcan", "release_trash"});
  // Segments follow each other from the first frame (the still lead-in is
  // the first action's); the way back at the end is unlabelled.
  const auto& s = *rec.labels;
  CHECK(s.front().first == 0);
  for (std::size_t k = 1; k < s.size(); ++k) CHECK(s[k].first == s[k - 1].last + 1);
  CHECK(s.back().last < rec.poses->frames() - 1);
  for (const auto& seg : s) CHECK(seg.last - seg.first >= 10);
}

TEST_CASE("tracking noise and dropouts are there, and can be switched off", "[demos]") {
  auto missing = [](const Recording& r) {
    int n = 0;
    for (int f = 0; f < r.poses->frames(); ++f)
      for (int e = 0; e < static_cast<int>(r.poses->entities.size()); ++e)
        n += r.poses->pose(f, e).valid() ? 0 : 1;
    return n;
  };
  DemoRig noisy;
  const auto with = noisy.cohort(noisy.request(3));
  CHECK(missing(with[0]) > 0);
  DemoRig clean("{tracking: {hand_noise: 0, object_noise: 0, dropout_probability: 0}}");
  const auto without = clean.cohort(clean.request(3));
  CHECK(missing(without[0]) == 0);
  // The fixed trashcan reads the same in every frame without noise.
  const PoseTrack& t = *without[0].poses;
  CHECK(t.pose(0, 1).position == t.pose(t.frames() - 1, 1).position);
}

TEST_CASE("every demonstration ends with the trash in the can and the hand back", "[demos]") {
  DemoRig rig("{tracking: {hand_noise: 0, object_noise: 0, dropout_probability: 0}}");
  const CollisionShape can(*rig.world.find("trashcan")->shape);
  for (const auto& rec : rig.cohort(rig.request(17, 2))) {
    const PoseTrack& t = *rec.poses;
    const int last = t.frames() - 1;
    CHECK(can.contains(t.pose(last, 1), t.pose(last, 0).position));
    const Eigen::Vector3d wrist = t.pose(last, 3).position - rig.model->gripper().wrist_offset;
    CHECK((wrist - rig.model->gripper().home).norm() < 0.03);  // fixed start/end (§4.3.2)
    // The trash lies still over the release's last frames (a stable post-condition).
    const Segment& release = rec.labels->back();
    CHECK((t.pose(release.last, 0).position - t.pose(release.last - 5, 0).position).norm() < 1e-9);
  }
}

TEST_CASE("profiles: placement spread, lid, hand above the trash, robot-like moves", "[demos]") {
  DemoRig rig("{tracking: {hand_noise: 0, object_noise: 0, dropout_probability: 0}}");
  auto trash_ys = [&](const std::vector<Recording>& recs) {
    std::vector<double> ys;
    for (const auto& r : recs) ys.push_back(first_valid(*r.poses, 0).y());
    return ys;
  };
  auto spread = [](std::vector<double> v) {
    return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
  };
  CHECK(spread(trash_ys(rig.cohort(rig.request(1, 1, "careful")))) > 0.25);  // end to end
  CHECK(spread(trash_ys(rig.cohort(rig.request(1, 1, "marginal_placement")))) < 0.10);

  const auto lid = rig.cohort(rig.request(1, 1, "lid_user"));
  CHECK(actions_of(lid[0]) == std::vector<std::string>{"move_to_lid", "grasp_lid",
                                                       "move_to_drop_off", "release_lid",
                                                       "move_to_trash", "grasp_trash",
                                                       "move_to_trashcan", "release_trash"});
  const PoseTrack& t = *lid[0].poses;
  CHECK(std::abs(t.pose(0, 2).position.z() - 0.29) < 0.002);                // lid starts on the rim
  CHECK(std::abs(t.pose(t.frames() - 1, 2).position.z() - 0.014) < 0.002);  // set aside

  const auto above = rig.cohort(rig.request(1, 1, "hand_above_trash"));
  CHECK(actions_of(above[0]).front() == "grasp_trash");

  // Right-angled moves: between frames the hand moves along one axis at a time.
  const auto robot_like = rig.cohort(rig.request(1, 1, "robot_like"));
  const PoseTrack& r = *robot_like[0].poses;
  const Segment& reach = robot_like[0].labels->front();
  int single_axis = 0, moving = 0;
  const int hold = static_cast<int>(builtin_profiles().at("robot_like").hold_s * 30);
  const int idle = static_cast<int>(builtin_profiles().at("robot_like").idle_s * 30);
  for (int f = reach.first + idle + 1; f <= reach.last - hold; ++f) {  // not the still ends
    const Eigen::Vector3d d = (r.pose(f, 3).position - r.pose(f - 1, 3).position).cwiseAbs();
    if (d.maxCoeff() < 1e-4) continue;
    ++moving;
    single_axis += (d.array() > 1e-6).count() == 1 ? 1 : 0;
  }
  CHECK(single_axis == moving);
}

TEST_CASE("the pilot mixture and custom profiles", "[demos]") {
  DemoRig rig("{profiles: {hasty: {base: natural, speed: 0.6}}}");
  const auto pilot = rig.cohort(rig.request(9, 6, "pilot"));
  CHECK(pilot.size() == 18);
  std::set<std::string> participants;
  for (const auto& r : pilot) participants.insert(r.meta.participant);
  CHECK(participants.size() == 6);
  const auto slow = rig.cohort(rig.request(9, 1, "natural"));
  const auto fast = rig.cohort(rig.request(9, 1, "hasty"));
  CHECK(fast[0].poses->frames() < slow[0].poses->frames());
  CHECK_THROWS_WITH(rig.cohort(rig.request(1, 1, "sloppy")),
                    Catch::Contains("unknown profile 'sloppy'"));
}

TEST_CASE("a grasp shown again after a reach that moves no frame labels no empty segment",
          "[demos]") {
  // The pilot cohort of bench_segmentation (seed 2024): some demonstrations
  // fail a grasp with the hand still where the reach again would end.
  const Pipeline p =
      load_pipeline(test::source_dir() / "pipelines/trash_disposal_classifier.yaml", nullptr);
  const World world = World::load(p.world);
  SyntheticDemos demos;  // the plugin's defaults, as the benchmark
  demos.configure_with(YAML::Load("{}"), SceneModel::from_world(world), p, SourceLocation{});
  DemoRequest request;
  request.participants = 22;
  request.demos_per_participant = 3;
  request.seed = 2024;
  request.profile = "pilot";
  int segments = 0;
  for (const auto& plan : demos.plan_cohort(request)) {
    const Recording r = demos.record(plan, SyntheticDemos::demo_seed(request.seed, plan));
    for (const auto& s : *r.labels) {
      INFO(r.id() << ": " << s.action << " [" << s.first << ", " << s.last << "]");
      CHECK(s.first <= s.last);
      CHECK(s.last < r.poses->frames());
      ++segments;
    }
  }
  CHECK(segments > 66 * 4);
}

TEST_CASE("human and robot give the same features when they do the same", "[demos][sim]") {
  // The condition features at the end of each action (the post-condition
  // frames) for a noise-free careful human and for the robot in the same
  // start state.
  DemoRig rig("{tracking: {hand_noise: 0, object_noise: 0, dropout_probability: 0}}");
  const auto features = condition_feature_specs(rig.pipeline);
  std::vector<std::string> entities;
  for (const auto& e : rig.pipeline.entities) entities.push_back(e.name);
  const FeatureComputer computer(features, entities, &rig.world);

  const auto plan = rig.demos.plan_cohort(rig.request(21)).front();
  const Recording human = rig.demos.record(plan, 99);

  SimTabletop sim;
  sim.configure_with(YAML::Load("{start: {trash: {randomize: {lo: [0,0,0], hi: [0,0,0]}}}}"),
                     rig.model, SourceLocation{});
  sim.bind_actions(rig.pipeline.actions);
  sim.reset(0);
  sim.scene().place(rig.model->index("trash"), first_valid(*human.poses, 0));
  for (int k = 0; k < 100; ++k) sim.step(1.0 / 30);

  std::vector<double> robot(features.size()), person(features.size());
  for (const auto& seg : *human.labels) {
    const int a = rig.pipeline.action_index(seg.action);
    Status s = sim.start(a);
    for (int k = 0; k < 3000 && s == Status::Running; ++k) {
      sim.step(1.0 / 30);
      s = sim.update(a);
    }
    REQUIRE(s == Status::Success);
    computer.compute_frame(sim.observe(entities).poses, nullptr, 0, robot.data());
    std::vector<Pose> poses;
    for (int e = 0; e < static_cast<int>(entities.size()); ++e)
      poses.push_back(human.poses->pose(seg.last, e));
    computer.compute_frame(poses, nullptr, 0, person.data());
    for (std::size_t k = 0; k < features.size(); ++k) {
      INFO(seg.action << " " << features[k].name);
      // The human's hand ends within its precision (sd 1.5 mm per axis) and
      // tremor of the robot's goal.
      CHECK(robot[k] == Approx(person[k]).margin(0.01));
    }
  }
}

TEST_CASE(
    "the demonstrator is task-neutral: any pipeline's sequences, pilot profile, objects "
    "placed independently",
    "[demos]") {
  const Pipeline tower = load_pipeline(test::source_dir() / "pipelines/tower.yaml", nullptr);
  const World world = World::load(tower.world);
  SyntheticDemos demos;
  demos.configure_with(tower.stage("demos")->params, SceneModel::from_world(world), tower,
                       SourceLocation{tower.file.string(), 1, 1});
  DemoRequest r;
  r.participants = 3;
  r.demos_per_participant = 3;
  r.seed = 5;
  r.profile = "pilot";  // once refused on every task without the trash task's lid actions
  const auto plans = demos.plan_cohort(r);
  REQUIRE(plans.size() == 9);
  for (const auto& p : plans) {
    CHECK(p.actions.size() == 8);
    CHECK(p.setup.empty());
    REQUIRE(p.placement_slots.size() == 3);  // block_a, block_b, block_c
  }
  // Each object its own slots: over the cohort, B's and C's slots differ in
  // some demonstration (in lockstep they never would).
  int differ = 0;
  for (const auto& p : plans) differ += p.placement_slots[1] != p.placement_slots[2];
  CHECK(differ > 0);
  const Recording rec = demos.record(plans[0], SyntheticDemos::demo_seed(r.seed, plans[0]));
  CHECK(action_sequence(*rec.labels) == plans[0].actions);
}
