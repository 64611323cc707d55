// sim_tabletop: start states, reactive primitives, falling objects, the hand
// landmark mapping, scenarios' deviations and disturbances, input errors.
#include <catch2/catch.hpp>

#include "ilbert/geometry.hpp"
#include "ilbert/pipeline.hpp"
#include "support/test_util.hpp"
#include "tabletop_common/sim_backend.hpp"

using namespace ilbert;
using namespace ilbert::tabletop;

namespace {

constexpr double kDt = 1.0 / 30.0;

struct Rig {
  Pipeline pipeline;
  World world;
  std::shared_ptr<const SceneModel> model;
  SimTabletop sim;

  explicit Rig(const std::string& params_yaml = "{}") {
    pipeline = load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", nullptr);
    world = World::load(pipeline.world);
    model = SceneModel::from_world(world);
    sim.configure_with(YAML::Load(params_yaml), model,
                       SourceLocation{pipeline.file.string(), 1, 1});
    sim.bind_actions(pipeline.actions);
  }
  int action(const std::string& name) const { return pipeline.action_index(name); }
  int object(const std::string& name) const { return model->index(name); }
  Eigen::Vector3d position(const std::string& name) const {
    return sim.scene().pose(object(name)).position;
  }
  bool trash_in_can() const {
    const CollisionShape can(*world.find("trashcan")->shape);
    return can.contains(sim.scene().pose(object("trashcan")), position("trash"));
  }
  /// Runs an action until it ends; returns its status and the steps taken.
  std::pair<Status, int> run(const std::string& name, int max_steps = 3000) {
    const int a = action(name);
    Status s = sim.start(a);
    int steps = 0;
    for (; steps < max_steps && s == Status::Running; ++steps) {
      sim.step(kDt);
      s = sim.update(a);
    }
    return {s, steps};
  }
};

double finger_distance(const PoseFrame& f) {
  return (f.poses[1].position - f.poses[2].position).norm();
}

}  // namespace

TEST_CASE("reset draws the start from the world's area, reproducibly", "[sim]") {
  Rig rig;
  rig.sim.reset(7);
  const Eigen::Vector3d first = rig.position("trash");
  rig.sim.reset(7);
  CHECK(rig.position("trash") == first);
  rig.sim.reset(8);
  CHECK(rig.position("trash") != first);
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    rig.sim.reset(seed);
    const Eigen::Vector3d p = rig.position("trash");
    CHECK(p.x() >= 0.43 - 1e-9);
    CHECK(p.x() <= 0.47 + 1e-9);
    CHECK(p.y() >= 0.10 - 1e-9);
    CHECK(p.y() <= 0.40 + 1e-9);
    CHECK(p.z() == Approx(0.05).margin(0.001));  // settled on the table
  }
  CHECK(rig.sim.scene().tcp() == rig.model->gripper().home);
  CHECK(rig.sim.time() == 0.0);
}

TEST_CASE("move_to runs at bounded speed, ends at target + offset, can be halted", "[sim]") {
  Rig rig;
  rig.sim.reset(3);
  const int a = rig.action("move_to_trash");
  const Eigen::Vector3d goal = rig.position("trash") + Eigen::Vector3d(0, 0, 0.02);
  REQUIRE(rig.sim.start(a) == Status::Running);
  Eigen::Vector3d last = rig.sim.scene().tcp();
  double fastest = 0;
  for (int k = 0; k < 10; ++k) {
    rig.sim.step(kDt);
    CHECK(rig.sim.update(a) == Status::Running);
    fastest = std::max(fastest, (rig.sim.scene().tcp() - last).norm() / kDt);
    last = rig.sim.scene().tcp();
  }
  CHECK(fastest <= rig.model->gripper().max_speed + 1e-9);
  rig.sim.halt(a);
  const Eigen::Vector3d halted = rig.sim.scene().tcp();
  for (int k = 0; k < 10; ++k) rig.sim.step(kDt);
  CHECK(rig.sim.scene().tcp() == halted);  // halt leaves the gripper where it is
  CHECK((halted - goal).norm() > 0.05);

  const auto [status, steps] = rig.run("move_to_trash");
  CHECK(status == Status::Success);
  CHECK((rig.sim.scene().tcp() - goal).norm() <= rig.model->gripper().position_tolerance);
  CHECK(rig.sim.start(a) == Status::Success);  // already there
}

TEST_CASE("the trash task by hand: grasp, carry, release into the can", "[sim]") {
  Rig rig;
  rig.sim.reset(11);
  const std::vector<std::string> entities = {"hand.wrist", "hand.thumb", "hand.index"};
  CHECK(finger_distance(rig.sim.observe(entities)) == Approx(0.14));  // open: mapped max

  REQUIRE(rig.run("move_to_trash").first == Status::Success);
  REQUIRE(rig.run("grasp_trash").first == Status::Success);
  CHECK(rig.sim.scene().held() == rig.object("trash"));
  // Holding a 4.5 cm box: landmark distance = gap + 2 pads = 5.5 cm.
  CHECK(finger_distance(rig.sim.observe(entities)) == Approx(0.055).margin(1e-9));
  const PoseFrame f = rig.sim.observe(entities);
  CHECK(f.poses[0].position.isApprox(rig.sim.scene().tcp() + rig.model->gripper().wrist_offset));

  const Eigen::Vector3d lift = rig.position("trash") - rig.sim.scene().tcp();
  REQUIRE(rig.run("move_to_trashcan").first == Status::Success);
  CHECK((rig.position("trash") - rig.sim.scene().tcp()).isApprox(lift));  // carried along
  CHECK_FALSE(rig.trash_in_can());

  const auto [status, steps] = rig.run("release_trash");
  CHECK(status == Status::Success);
  CHECK(rig.sim.scene().held() == -1);
  CHECK_FALSE(rig.sim.scene().any_falling());
  CHECK(rig.trash_in_can());
  // Resting on the bin's raised floor (4 cm insert on a 5 mm bottom).
  CHECK(rig.position("trash").z() == Approx(0.005 + 0.04 + 0.05).margin(0.001));
  CHECK(finger_distance(rig.sim.observe(entities)) == Approx(0.14));
}

TEST_CASE("grasping where nothing is between the fingers fails", "[sim]") {
  Rig rig("{action_overrides: {grasp_trash: {approach: false}}}");
  rig.sim.reset(2);
  const auto [status, steps] = rig.run("grasp_trash");
  CHECK(status == Status::Failure);
  CHECK(rig.sim.scene().held() == -1);
  CHECK(rig.sim.scene().gap() == Approx(rig.model->gripper().min_gap));
}

TEST_CASE("a released object falls onto the table when not above the can", "[sim]") {
  Rig rig;
  rig.sim.reset(5);
  REQUIRE(rig.run("move_to_trash").first == Status::Success);
  REQUIRE(rig.run("grasp_trash").first == Status::Success);
  const Eigen::Vector3d start = rig.position("trash");
  rig.sim.scene().set_tcp(rig.sim.scene().tcp() + Eigen::Vector3d(0, 0, 0.2));
  REQUIRE(rig.run("release_trash").first == Status::Success);
  CHECK(rig.position("trash").z() == Approx(0.05).margin(0.001));
  CHECK(rig.position("trash").head<2>().isApprox(start.head<2>()));
}

TEST_CASE("action_overrides move the robot's end points (pre-grasp pose)", "[sim]") {
  Rig rig("{action_overrides: {move_to_trash: {offset: [0, 0, 0.16]}}}");
  rig.sim.reset(4);
  REQUIRE(rig.run("move_to_trash").first == Status::Success);
  CHECK(rig.sim.scene().tcp().z() == Approx(rig.position("trash").z() + 0.16).margin(0.002));
  // The grasp descends first (approach), then closes.
  REQUIRE(rig.run("grasp_trash").first == Status::Success);
  CHECK(rig.sim.scene().held() == rig.object("trash"));
}

TEST_CASE("start overrides put the trash outside the demonstrated area", "[sim]") {
  Rig rig(
      "{start: {trash: {position: [0.45, 0.55, 0.05], randomize: {lo: [0,0,0], hi: [0,0,0]}}}}");
  rig.sim.reset(9);
  CHECK(rig.position("trash").isApprox(Eigen::Vector3d(0.45, 0.55, 0.05), 1e-3));
}

TEST_CASE("place_on puts the lid on the can; trash released there stays out", "[sim]") {
  Rig rig("{disturbances: [{kind: place_on, entity: lid, on: trashcan}]}");
  rig.sim.reset(1);
  const Eigen::Vector3d lid = rig.position("lid");
  CHECK(lid.head<2>().isApprox(rig.position("trashcan").head<2>(), 1e-9));
  CHECK(lid.z() == Approx(0.28 + 0.01).margin(0.001));  // on the rim
  REQUIRE(rig.run("move_to_trash").first == Status::Success);
  REQUIRE(rig.run("grasp_trash").first == Status::Success);
  REQUIRE(rig.run("move_to_trashcan").first == Status::Success);
  REQUIRE(rig.run("release_trash").first == Status::Success);
  CHECK_FALSE(rig.trash_in_can());
  CHECK(rig.position("trash").z() == Approx(0.29 + 0.01 + 0.05).margin(0.001));  // on the lid
}

TEST_CASE("the lid can be set aside onto the drop-off mat", "[sim]") {
  Rig rig("{disturbances: [{kind: place_on, entity: lid, on: trashcan}]}");
  rig.sim.reset(1);
  REQUIRE(rig.run("move_to_lid").first == Status::Success);
  REQUIRE(rig.run("grasp_lid").first == Status::Success);
  REQUIRE(rig.run("move_to_drop_off").first == Status::Success);
  REQUIRE(rig.run("release_lid").first == Status::Success);
  const Eigen::Vector3d lid = rig.position("lid"), mat = rig.position("drop_off");
  CHECK((lid.head<2>() - mat.head<2>()).norm() < 0.01);
  CHECK(lid.z() == Approx(0.004 + 0.01).margin(0.001));
}

TEST_CASE("take_grasped during Move-to-Trashcan: trash back at its start, gripper open",
          "[sim][reactivity]") {
  Rig rig("{disturbances: [{kind: take_grasped, during: move_to_trashcan, after_s: 0.4}]}");
  rig.sim.reset(6);
  const Eigen::Vector3d start = rig.position("trash");
  REQUIRE(rig.run("move_to_trash").first == Status::Success);
  REQUIRE(rig.run("grasp_trash").first == Status::Success);
  const int carry = rig.action("move_to_trashcan");
  REQUIRE(rig.sim.start(carry) == Status::Running);
  for (int k = 0; k < 11; ++k) rig.sim.step(kDt);
  CHECK(rig.sim.scene().held() == rig.object("trash"));  // fires at 0.4 s: tick 12
  CHECK(rig.sim.disturbances().empty());
  rig.sim.step(kDt);
  CHECK(rig.sim.scene().held() == -1);
  // What evaluations read to tell a trial that met its disturbance (Figure 10).
  REQUIRE(rig.sim.disturbances().size() == 1);
  CHECK(rig.sim.disturbances()[0].rfind("take_grasped trash during move_to_trashcan at ", 0) == 0);
  CHECK((rig.position("trash") - start).norm() < 0.001);
  CHECK(rig.sim.scene().gap() == Approx(rig.model->gripper().stroke));
  // The backend keeps moving until the tree halts it; the tree then re-runs
  // Move-to-Trash, which works from here.
  rig.sim.halt(carry);
  REQUIRE(rig.run("move_to_trash").first == Status::Success);
  REQUIRE(rig.run("grasp_trash").first == Status::Success);
  REQUIRE(rig.run("move_to_trashcan").first == Status::Success);
  REQUIRE(rig.run("release_trash").first == Status::Success);
  CHECK(rig.trash_in_can());
  CHECK(rig.sim.disturbances().size() == 1);  // fired once
  rig.sim.reset(6);
  CHECK(rig.sim.disturbances().empty());
}

TEST_CASE("a take of the held object with nothing held is no disturbance", "[sim][reactivity]") {
  Rig rig("{disturbances: [{kind: take_grasped, during: move_to_trashcan, after_s: 0.0}]}");
  rig.sim.reset(6);
  // Carry without a grasp: the disturbance comes due and finds nothing held.
  const int carry = rig.action("move_to_trashcan");
  REQUIRE(rig.sim.start(carry) == Status::Running);
  for (int k = 0; k < 5; ++k) rig.sim.step(kDt);
  CHECK(rig.sim.disturbances().empty());
}

TEST_CASE("observation noise is seeded and unknown names are missing", "[sim]") {
  Rig rig("{observation_noise: 0.002}");
  rig.sim.reset(3);
  const auto a = rig.sim.observe({"trash", "nothing_here"});
  rig.sim.reset(3);
  const auto b = rig.sim.observe({"trash", "nothing_here"});
  CHECK(a.poses[0].position == b.poses[0].position);
  CHECK(a.poses[0].position != rig.position("trash"));
  CHECK_FALSE(a.poses[1].valid());
}

TEST_CASE("bad actions and params are input errors at their line", "[sim][errors]") {
  const Pipeline pipeline =
      load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", nullptr);
  const auto model = SceneModel::from_world(World::load(pipeline.world));
  const SourceLocation where{pipeline.file.string(), 1, 1};

  SECTION("target entity not in the world") {
    auto actions = pipeline.actions;
    actions[0].params = YAML::Load("# line 1\n{target: ghost, offset: [0, 0, 0]}");
    actions[0].where.file = "p.yaml";
    SimTabletop sim;
    sim.configure_with(YAML::Load("{}"), model, where);
    try {
      sim.bind_actions(actions);
      FAIL("expected an InputError");
    } catch (const InputError& e) {
      CHECK(e.message().find("'ghost' is not in the world") != std::string::npos);
      CHECK(e.where().file == "p.yaml");
      CHECK(e.where().line == 2);
    }
  }
  SECTION("unknown primitive") {
    auto actions = pipeline.actions;
    actions[1].primitive = "teleport";
    SimTabletop sim;
    sim.configure_with(YAML::Load("{}"), model, where);
    CHECK_THROWS_WITH(sim.bind_actions(actions), Catch::Contains("unknown primitive 'teleport'"));
  }
  SECTION("grasping a fixture") {
    auto actions = pipeline.actions;
    actions[1].params = YAML::Load("{target: trashcan}");
    SimTabletop sim;
    sim.configure_with(YAML::Load("{}"), model, where);
    CHECK_THROWS_WITH(sim.bind_actions(actions), Catch::Contains("cannot be grasped"));
  }
  SECTION("unknown primitive param") {
    auto actions = pipeline.actions;
    actions[3].params = YAML::Load("{hieght: 0.2}");
    SimTabletop sim;
    sim.configure_with(YAML::Load("{}"), model, where);
    CHECK_THROWS_WITH(sim.bind_actions(actions), Catch::Contains("hieght"));
  }
  SECTION("overrides and disturbances must name real actions and entities") {
    SimTabletop sim;
    sim.configure_with(YAML::Load("{action_overrides: {fly: {}}}"), model, where);
    CHECK_THROWS_WITH(sim.bind_actions(pipeline.actions), Catch::Contains("'fly'"));
    SimTabletop other;
    CHECK_THROWS_WITH(
        other.configure_with(
            YAML::Load("{disturbances: [{kind: move, entity: ghost, to: [0,0,0]}]}"), model, where),
        Catch::Contains("'ghost'"));
  }
}
