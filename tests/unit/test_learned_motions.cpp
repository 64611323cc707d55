// Actions that move as they were shown (issue 28): `motion: learned` in the
// pipeline, motions.yaml in the model folder, the simulator following a
// learned motion in process and behind `ilbert serve-backend`, the motion's
// reference in bt.xml, and refinement's extra demonstrations updating the
// motions (undo restores them).
#include <catch2/catch.hpp>
#include <chrono>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <thread>

#include "ilbert/motions.hpp"
#include "ilbert/refinement.hpp"
#include "support/robot_process.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"
#include "support/web_rig.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

fs::path trash_file() { return test::source_dir() / "pipelines/trash_disposal.yaml"; }

/// The trash pipeline with learned motions on the reach and the carry, the
/// grasp and the release kept as primitives.
Pipeline mixed_pipeline(const PluginRegistry& registry) {
  Pipeline p = load_pipeline(trash_file(), &registry);
  for (const char* name : {"move_to_trash", "move_to_trashcan"})
    set_motion(p, p.actions[static_cast<std::size_t>(p.action_index(name))], "learned");
  return p;
}

/// Three humanlike demonstrations of one participant, recorded in `dir`.
std::vector<Demonstration> humanlike_demos(Session& s, const fs::path& dir, std::uint64_t seed) {
  DemoRequest req;
  req.out_dir = dir;
  req.demos_per_participant = 3;
  req.seed = seed;
  req.profile = "humanlike";
  return s.prepare_all(s.make_demos(req));
}

LearnedModel learn(Session& s, const fs::path& dir, std::uint64_t seed) {
  return s.learn(humanlike_demos(s, dir, seed));
}

/// dis_z_trash_trashcan when release_trash first runs: where the carry ended.
double release_height(Session& s, const LearnedModel& m, std::uint64_t seed,
                      ExecutionReport* report = nullptr) {
  const int release = m.model.action_index("release_trash");
  const auto& f = m.model.features;
  const int z = static_cast<int>(std::find(f.begin(), f.end(), "dis_z_trash_trashcan") - f.begin());
  double at = std::nan("");
  ExecuteOptions eo;
  eo.seed = seed;
  eo.on_tick = [&](const TickReport& r, const std::vector<double>& values) {
    if (r.running_action == release && std::isnan(at)) at = values[static_cast<std::size_t>(z)];
  };
  const ExecutionReport r = s.execute(m, eo);
  if (report) *report = r;
  return at;
}

}  // namespace

TEST_CASE(
    "a pipeline mixing learned and fixed actions runs in the simulator and over serve-backend",
    "[motion][net]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session mixed(mixed_pipeline(*registry), *registry, quiet);
  Session fixed(load_pipeline(trash_file(), registry.get()), *registry, quiet);
  test::TempDir dir("motions_mixed");
  const LearnedModel m = learn(mixed, dir / "recordings", 1);
  REQUIRE(m.motions.size() == 2);
  CHECK(m.motions[0].name == "move_to_trash");
  CHECK(m.motions[1].name == "move_to_trashcan");
  for (const auto& mo : m.motions) {
    CHECK(mo.plugin == "dmp");
    CHECK(mo.segments == 3);
  }

  // In process: it succeeds, and the carry ends where the people released
  // (the demonstrations' heights), not 35 cm above the can as the primitive.
  ExecutionReport here;
  const double learned_z = release_height(mixed, m, 1, &here);
  INFO(here.failure);
  CHECK(here.success);
  // The same demonstrations learned with the primitives.
  const LearnedModel as_primitives = learn(fixed, dir / "recordings_fixed", 1);
  CHECK(as_primitives.motions.empty());
  const double primitive_z = release_height(fixed, as_primitives, 1);
  INFO("release height: learned " << learned_z << ", primitive " << primitive_z);
  CHECK(std::abs(learned_z - primitive_z) > 0.02);
  const ActionModel* carry = m.model.find_action("move_to_trashcan");
  REQUIRE(carry);

  // Over the robot protocol: the follow op moves the served simulator the
  // same way, pose for pose.
  test::RobotProcess robot(trash_file(), "ipc://" + (dir / "robot").string());
  Session net(test::over_network(mixed.pipeline(), robot.endpoint()), *registry, quiet);
  ExecuteOptions eo;
  eo.seed = 1;
  const ExecutionReport there = net.execute(m, eo);
  INFO(there.failure);
  CHECK(there.success);
  CHECK(there.fault.empty());
  CHECK(there.actions_started == here.actions_started);
  CHECK(there.ticks == here.ticks);
  CHECK(there.final_features == here.final_features);

  // The model folder: motions.yaml beside conditions.yaml, the action nodes
  // of bt.xml carrying the motion's reference, and back again.
  save_model(m, dir / "model");
  REQUIRE(fs::exists(dir / "model/motions.yaml"));
  const std::string motions = test::read_text(dir / "model/motions.yaml");
  CHECK(motions.find("ilbert_motions: 1") != std::string::npos);
  const std::string xml = test::read_text(dir / "model/bt.xml");
  CHECK(xml.find("<move_to_trash motion=\"move_to_trash\"") != std::string::npos);
  CHECK(xml.find("<move_to_trashcan motion=\"move_to_trashcan\"") != std::string::npos);
  CHECK(xml.find("<grasp_trash motion=") == std::string::npos);
  CHECK(xml.find("<input_port name=\"motion\"") != std::string::npos);
  const LearnedModel loaded = load_model(dir / "model", mixed.pipeline());
  REQUIRE(loaded.motions.size() == 2);
  const ExecutionReport again = mixed.execute(loaded, eo);
  CHECK(again.final_features == here.final_features);
  // A model folder without motions has none on disk either.
  save_model(as_primitives, dir / "model");
  CHECK_FALSE(fs::exists(dir / "model/motions.yaml"));
}

TEST_CASE("motion: in a pipeline is checked with the place of the mistake", "[motion]") {
  auto registry = PluginRegistry::discover();
  test::TempDir dir("motions_validate");
  std::string text = test::read_text(trash_file());
  // move_to_drop_off's target (the mat) is no pipeline entity: no
  // demonstration tracks it. move_to_trash names a plugin that is none.
  text = std::regex_replace(text, std::regex("(  - name: move_to_drop_off\\n)"),
                            "$1    motion: learned\n");
  text = std::regex_replace(text, std::regex("(  - name: move_to_trash\\n)"),
                            "$1    motion: no_such_learner\n");
  text =
      std::regex_replace(text, std::regex("(  - name: grasp_trash\\n)"), "$1    motion: learned\n");
  const fs::path file = dir / "trash_disposal.yaml";
  test::write_text(file, text);
  fs::copy(test::source_dir() / "pipelines/worlds", dir / "worlds", fs::copy_options::recursive);
  try {
    load_pipeline(file, registry.get());
    FAIL("the pipeline loaded");
  } catch (const InputErrors& e) {
    std::string all;
    for (const auto& x : e.errors()) all += std::string(x.what()) + "\n";
    INFO(all);
    CHECK(e.errors().size() == 2);
    CHECK(all.find("'move_to_drop_off': its learned motion is relative to its target 'drop_off', "
                   "which is not among the pipeline's entities") != std::string::npos);
    CHECK(all.find("unknown motion_learner plugin 'no_such_learner' (known: dmp)") !=
          std::string::npos);
    CHECK(std::regex_search(all, std::regex("trash_disposal.yaml:[0-9]+:[0-9]+: action")));
  }
  // The command line says so with exit code 2.
  const auto r = test::run_cli("validate " + file.string());
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("drop_off") != std::string::npos);
}

TEST_CASE("extra demonstrations update the motions of the actions they show; undo restores them",
          "[motion][refinement]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Pipeline p = load_pipeline(trash_file(), registry.get());
  CHECK(use_learned_motions(p) == 7);  // all but move_to_drop_off (its mat is no entity)
  Session s(std::move(p), *registry, quiet);
  test::TempDir dir("motions_refine");
  DemoRequest req;
  req.out_dir = dir / "recordings";
  req.demos_per_participant = 3;
  req.seed = 1;
  save_model(s.learn(s.prepare_all(s.make_demos(req))), dir / "model");
  const LearnedModel before = load_model(dir / "model", s.pipeline());
  std::set<std::string> learned_before;
  for (const auto& m : before.motions) learned_before.insert(m.name);
  CHECK(learned_before.count("move_to_trash") == 1);
  CHECK(learned_before.count("move_to_lid") == 0);  // never shown without the lid

  ModelStore store = ModelStore::open(dir / "model", s.pipeline());
  auto teacher = s.make_teacher("", "lid_on_can");
  Refiner refiner(s, store, *teacher);
  ExecuteOptions eo;
  eo.scenario = "lid_on_can";
  eo.seed = 1;
  const RefinementReport r = refiner.execute(eo);
  INFO(r.execution.failure);
  CHECK(r.execution.success);
  const RefinementRecord* grow = nullptr;
  for (const auto& rec : r.records)
    if (rec.resolution == "grow") grow = &rec;
  REQUIRE(grow);
  // The lid's actions got motions from the extra demonstrations; the ones
  // they showed again learned on from them.
  std::map<std::string, int> after;
  for (const auto& m : store.model().motions) after[m.name] = m.segments;
  CHECK(after.count("move_to_lid") == 1);
  CHECK(after.count("grasp_lid") == 1);
  CHECK_FALSE(grow->motions_after.empty());
  for (const auto& m : grow->motions_before) CHECK(after.at(m.name) > m.segments);
  // On disk, and replayed from history.jsonl by a fresh store.
  CHECK(test::read_text(dir / "model/motions.yaml").find("move_to_lid") != std::string::npos);
  {
    ModelStore reopened = ModelStore::open(dir / "model", s.pipeline());
    CHECK(reopened.model().motions.size() == store.model().motions.size());
  }

  // Undo the grow: the motions are the learned ones again.
  while (store.undo_last()) {
  }
  std::map<std::string, int> undone;
  for (const auto& m : store.model().motions) undone[m.name] = m.segments;
  std::map<std::string, int> original;
  for (const auto& m : before.motions) original[m.name] = m.segments;
  CHECK(undone == original);
  CHECK(test::read_text(dir / "model/motions.yaml").find("move_to_lid") == std::string::npos);
}

TEST_CASE("a carry's learned motion moves the carried object: the robot puts it where people did",
          "[motion]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session mixed(mixed_pipeline(*registry), *registry, quiet);
  test::TempDir dir("motions_carried");
  const std::vector<Demonstration> demos = humanlike_demos(mixed, dir / "recordings", 1);
  const LearnedModel m = mixed.learn(demos);
  REQUIRE(m.motions.size() == 2);
  CHECK(m.motions[0].held.empty());     // the reach carries nothing
  CHECK(m.motions[1].held == "trash");  // the carry carries the trash
  CHECK(carried_entity(mixed.pipeline(), demos, "move_to_trashcan") == "trash");
  CHECK(carried_entity(mixed.pipeline(), demos, "move_to_trash").empty());

  // Where the people's carries ended: the trash's height above the can.
  const Pipeline& p = mixed.pipeline();
  const int z = p.feature_index("dis_z_trash_trashcan");
  double sum = 0.0;
  int n = 0;
  for (const auto& d : demos)
    for (const auto& seg : d.segments)
      if (seg.action == "move_to_trashcan") {
        sum += d.features.values(seg.last, z);
        ++n;
      }
  REQUIRE(n == 3);
  const double people = sum / n;
  // The robot ends its carry with the trash there too, though it holds the
  // trash at its own grasp point, not at a person's hand's offset: a motion
  // of the hand would put the trash where the hand's offset says.
  ExecutionReport report;
  const double robot = release_height(mixed, m, 1, &report);
  INFO(report.failure);
  CHECK(report.success);
  INFO("release height: robot " << robot << ", people " << people);
  CHECK(std::abs(robot - people) < 0.005);

  // motions.yaml says whose motion it is; a name that is no entity is refused.
  save_model(m, dir / "model");
  const std::string text = test::read_text(dir / "model/motions.yaml");
  CHECK(text.find("held: trash") != std::string::npos);
  CHECK(load_model(dir / "model", p).motions[1].held == "trash");
  test::write_text(dir / "model/motions.yaml",
                   std::regex_replace(text, std::regex("held: trash"), "held: bucket"));
  CHECK_THROWS_WITH(load_model(dir / "model", p),
                    Catch::Contains("motions.yaml:") && Catch::Contains("'bucket'"));
}

TEST_CASE("a tracking outlier neither loosens a held object nor bends a learned path", "[motion]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session mixed(mixed_pipeline(*registry), *registry, quiet);
  test::TempDir dir("motions_outlier");
  std::vector<Demonstration> demos = humanlike_demos(mixed, dir / "recordings", 1);
  const Pipeline& p = mixed.pipeline();
  const int wrist = p.entity_index("hand.wrist");
  REQUIRE(carried_entity(p, demos, "move_to_trashcan") == "trash");

  // One frame in the middle of the first carry and of the first reach sees
  // the wrist 15 cm off (the humanlike tracking's jumps: 5 cm per axis).
  Demonstration& d = demos.front();
  auto middle = [&](const std::string& action) {
    for (const auto& seg : d.segments)
      if (seg.action == action) return (seg.first + seg.last) / 2;
    FAIL("no segment of " << action);
    return 0;
  };
  const int carry = middle("move_to_trashcan"), reach = middle("move_to_trash");
  for (const int f : {carry, reach}) {
    Pose w = d.track.pose(f, wrist);
    REQUIRE(w.valid());
    w.position += Eigen::Vector3d(0.09, -0.09, 0.08);
    d.track.set_pose(f, wrist, w);
  }
  // The trash still moves with the hand: its offset jumped for one frame.
  CHECK(carried_entity(p, demos, "move_to_trashcan") == "trash");
  // The reach learned from the frames around the jump, not from the jump.
  const auto samples = motion_samples(p, d, "move_to_trash", "");
  REQUIRE(samples.size() == 1);
  int first = 0;
  for (const auto& seg : d.segments)
    if (seg.action == "move_to_trash") first = seg.first;
  const auto& pts = samples.front().points;
  const long k = reach - first;
  REQUIRE(k > 0);
  REQUIRE(k + 1 < pts.rows());
  const Eigen::Vector3d around =
      (pts.row(k - 1).head<3>() + pts.row(k + 1).head<3>()).transpose() / 2.0;
  INFO("the path at the outlier is " << (pts.row(k).head<3>().transpose() - around).norm()
                                     << " m off its neighbours");
  CHECK((pts.row(k).head<3>().transpose() - around).norm() < 0.01);
}

namespace {

// The distance of entities `x` and `y` on `b`.
double distance(const Backend& b, const std::string& x, const std::string& y) {
  const PoseFrame f = b.observe({x, y});
  return (f.poses[0].position - f.poses[1].position).norm();
}

// The thumb-index distance the simulated robot reports.
double fingers(const Backend& b) { return distance(b, "hand.thumb", "hand.index"); }

// Runs `action`, started with status `st`, until it ends (at most 20 s of
// simulated time).
Status run_to_end(Backend& b, int action, Status st) {
  for (int k = 0; k < 600 && st == Status::Running; ++k) {
    b.step(1.0 / 30.0);
    st = b.update(action);
  }
  return st;
}

// Runs `action` along `t` until it ends.
Status follow_to_end(Backend& b, int action, const Trajectory& t) {
  return run_to_end(b, action, b.start_following(action, t));
}

// Runs pipeline action `action`'s primitive until it ends.
Status run_primitive(Backend& b, int action) { return run_to_end(b, action, b.start(action)); }

// A straight path of the wrist, relative to `frame`, from `from` to `to`
// over `seconds`, the aperture going from `a0` through `a_mid` to `a1`.
Trajectory straight(const std::string& action, const std::string& frame,
                    const Eigen::Vector3d& from, const Eigen::Vector3d& to, double seconds,
                    double a0, double a_mid, double a1) {
  Trajectory t;
  t.action = action;
  t.motion = action;
  t.frame = frame;
  t.hand = "hand.wrist";
  for (int k = 0; k <= 30; ++k) {
    const double u = k / 30.0;
    const double a = u < 0.5 ? a0 + (a_mid - a0) * 2 * u : a_mid + (a1 - a_mid) * (2 * u - 1);
    t.points.push_back(Waypoint{seconds * u, from + u * (to - from), a});
  }
  return t;
}

}  // namespace

TEST_CASE("the simulator follows a learned aperture only where the primitive acts on the gripper",
          "[motion]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session s(load_pipeline(trash_file(), registry.get()), *registry, quiet);
  const Pipeline& p = s.pipeline();
  auto backend = s.make_backend("");
  backend->reset(1);
  REQUIRE(backend->can_follow());
  const auto rel = [&](const std::string& frame) {
    const PoseFrame f = backend->observe({"hand.wrist", frame});
    return Eigen::Vector3d(f.poses[0].position - f.poses[1].position);
  };
  const double open = fingers(*backend);
  // A reach whose shown aperture closes at the end (the segmenter's cut
  // into the grasp): the fingers stay as they were.
  const int reach = p.action_index("move_to_trash");
  const Eigen::Vector3d above(0.0, 0.0, 0.12);
  CHECK(follow_to_end(*backend, reach,
                      straight("move_to_trash", "trash", rel("trash"), above, 2.0, open, open,
                               0.03)) == Status::Success);
  CHECK(fingers(*backend) == Approx(open).margin(1e-9));
  CHECK((rel("trash") - above).norm() < 0.01);
  // A grasp whose person closed 3 cm beside where the gripper grips (their
  // hand's own offset) and closed on the way: the fingers never close on
  // the way, the primitive approaches its grasp point and takes the trash.
  const int grasp = p.action_index("grasp_trash");
  const Eigen::Vector3d beside = above + Eigen::Vector3d(0.03, 0.0, -0.02);
  CHECK(follow_to_end(*backend, grasp,
                      straight("grasp_trash", "trash", rel("trash"), beside, 1.0, open, open,
                               0.02)) == Status::Success);
  CHECK(fingers(*backend) < open - 0.02);  // closed on the trash
  // It holds the trash: a carry moves it.
  const PoseFrame before = backend->observe({"trash"});
  const int carry = p.action_index("move_to_trashcan");
  CHECK(follow_to_end(*backend, carry,
                      straight("move_to_trashcan", "trashcan", rel("trashcan"),
                               Eigen::Vector3d(0.0, 0.0, 0.45), 3.0, 0.0, 0.0, 0.0)) ==
        Status::Success);
  CHECK((backend->observe({"trash"}).poses[0].position - before.poses[0].position).norm() > 0.1);
  // A release whose person let go with the hand barely open and half closed
  // it after: the fingers never close again, and the gripper ends as open as
  // its release primitive leaves it (the robot's open width, not the
  // person's), the trash let go.
  const int release = p.action_index("release_trash");
  const double closed = fingers(*backend);
  const Eigen::Vector3d wrist = backend->observe({"hand.wrist"}).poses[0].position;
  CHECK(follow_to_end(*backend, release,
                      straight("release_trash", "", wrist, wrist + Eigen::Vector3d(0, 0, 0.02), 1.0,
                               closed, closed + 0.02, closed + 0.005)) == Status::Success);
  CHECK(fingers(*backend) == Approx(open).margin(1e-6));
  const auto facts = backend->facts();
  CHECK(std::find(facts.begin(), facts.end(), "held:trash") == facts.end());
}

TEST_CASE("without a teacher a learned motion may take three times its planned duration",
          "[motion][fault]") {
  // A robot three times slower than the shipped one: the reach, following
  // the people's motion at 0.08 m/s, takes longer than the default that 3
  // times its demonstrations' duration gives.
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  test::TempDir dir("motions_timeout");
  fs::copy(test::source_dir() / "pipelines/worlds", dir / "worlds", fs::copy_options::recursive);
  const fs::path world = dir / "worlds/tabletop_trash.yaml";
  test::write_text(world, std::regex_replace(test::read_text(world), std::regex("max_speed: 0.25"),
                                             "max_speed: 0.08"));
  test::write_text(dir / "trash_disposal.yaml", test::read_text(trash_file()));
  Pipeline p = load_pipeline(dir / "trash_disposal.yaml", registry.get());
  set_motion(p, p.actions[static_cast<std::size_t>(p.action_index("move_to_trash"))], "learned");
  Session s(std::move(p), *registry, quiet);
  const LearnedModel m = learn(s, dir / "recordings", 1);
  const ActionModel* reach = m.model.find_action("move_to_trash");
  REQUIRE(reach);
  auto backend = s.make_backend("");
  backend->reset(1);
  const Trajectory planned = plan_motion(
      s.pipeline(),
      s.pipeline().actions[static_cast<std::size_t>(s.pipeline().action_index("move_to_trash"))],
      m.motions.front(), *s.motion_learners().at("dmp"), *backend);
  INFO("planned " << planned.duration() << " s, default timeout " << default_timeout(*reach));
  REQUIRE(planned.duration() > default_timeout(*reach));
  const ExecutionReport r = s.execute(m, ExecuteOptions{});
  INFO(r.failure);
  CHECK(r.failure.find("action move_to_trash ran") == std::string::npos);
  CHECK(r.success);
}

TEST_CASE("serve: while an action follows its learned motion the picture draws its path",
          "[motion][web]") {
  test::TempDir dir("motions_web");
  const std::string text =
      std::regex_replace(test::read_text(trash_file()), std::regex("(  - name: move_to_trash\\n)"),
                         "$1    motion: learned\n");
  const fs::path file = dir / "trash_disposal.yaml";
  test::write_text(file, text);
  fs::copy(test::source_dir() / "pipelines/worlds", dir / "worlds", fs::copy_options::recursive);
  REQUIRE(test::run_cli("demos '" + file.string() + "' --seed 1 --out '" +
                        (dir / "demos").string() + "'")
              .exit_code == 0);
  const auto learned =
      test::run_cli("learn '" + file.string() + "' --demos '" + (dir / "demos").string() +
                    "' --out '" + (dir / "model").string() + "'");
  INFO(learned.err);
  REQUIRE(learned.exit_code == 0);
  REQUIRE(fs::exists(dir / "model/motions.yaml"));

  test::WebServer server(dir / "model", {}, file);
  const int port = server.port();
  REQUIRE(port > 0);
  auto orange = [&] {
    const auto a = test::http(port, "GET", "/api/scene.png");
    const cv::Mat m =
        cv::imdecode(std::vector<uchar>(a.body.begin(), a.body.end()), cv::IMREAD_COLOR);
    cv::Mat mask;
    cv::inRange(m, cv::Scalar(0, 110, 225), cv::Scalar(40, 170, 255), mask);
    return cv::countNonZero(mask);
  };
  const long before = orange();
  REQUIRE(test::http(port, "POST", "/api/run", server.page_headers(), R"({"seed": 1, "speed": 2})")
              .status == 200);
  // The reach comes first and follows its learned motion: its path shows.
  long most = 0;
  for (int k = 0; k < 100 && most < before + 150; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    most = std::max<long>(most, orange());
  }
  CHECK(most > before + 150);
  test::http(port, "POST", "/api/stop", server.page_headers(), "{}");
}

TEST_CASE("a release's learned motion follows what it lets go, however far the gripper dropped it",
          "[motion]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Pipeline tower = load_pipeline(test::source_dir() / "pipelines/tower.yaml", registry.get());
  REQUIRE(use_learned_motions(tower) == 8);
  Session s(std::move(tower), *registry, quiet);
  const Pipeline& p = s.pipeline();
  test::TempDir dir("motions_release");
  const std::vector<Demonstration> demos = humanlike_demos(s, dir / "recordings", 1);
  // What the carry before it carried: a release has no target of its own.
  CHECK(released_entity(p, demos, "release_b") == "block_b");
  CHECK(released_entity(p, demos, "release_c") == "block_c");
  CHECK(released_entity(p, demos, "move_to_c").empty());  // relative to its target
  const std::vector<LearnedMotion> motions = learn_motions(p, demos, s.motion_learners());
  const auto motion = [&](const std::string& name) {
    const auto it = std::find_if(motions.begin(), motions.end(),
                                 [&](const LearnedMotion& m) { return m.name == name; });
    REQUIRE(it != motions.end());
    return *it;
  };
  const LearnedMotion release = motion("release_b");
  CHECK(release.follows == "block_b");
  CHECK(release.held.empty());
  CHECK(motion("carry_b_onto_a").held == "block_b");
  CHECK(motion("carry_b_onto_a").follows.empty());  // it carries; it lets nothing go

  // The robot lets B go from where its carry ended, or 3 cm higher: the
  // block falls 3 cm further. Following the block, the hand ends at the
  // same distance from it; relative to where the hand started, 3 cm further.
  const int carry = p.action_index("carry_b_onto_a"), drop = p.action_index("release_b");
  const auto hand_to_block_after = [&](const LearnedMotion& m, double higher) {
    auto backend = s.make_backend("");
    backend->reset(1);
    for (const char* a : {"move_to_b", "grasp_b", "carry_b_onto_a"})
      REQUIRE(run_primitive(*backend, p.action_index(a)) == Status::Success);
    const Eigen::Vector3d wrist = backend->observe({"hand.wrist"}).poses[0].position;
    REQUIRE(follow_to_end(*backend, carry,
                          straight("carry_b_onto_a", "", wrist,
                                   wrist + Eigen::Vector3d(0, 0, higher), 0.5, 0.0, 0.0, 0.0)) ==
            Status::Success);
    const Trajectory t = plan_motion(p, p.actions[static_cast<std::size_t>(drop)], m,
                                     *s.motion_learners().at("dmp"), *backend);
    CHECK(t.frame == (m.follows.empty() ? "" : "block_b"));
    CHECK(follow_to_end(*backend, drop, t) == Status::Success);
    for (int k = 0; k < 30; ++k) backend->step(1.0 / 30.0);  // B settles on A
    CHECK(distance(*backend, "block_b", "block_a") < 0.07);  // it stands on A
    return distance(*backend, "hand.wrist", "block_b");
  };
  const double low = hand_to_block_after(release, 0.0), high = hand_to_block_after(release, 0.03);
  INFO("following B: " << low << " m and " << high << " m from it");
  CHECK(std::abs(high - low) < 0.005);
  LearnedMotion unfollowed = release;
  unfollowed.follows.clear();
  const double low0 = hand_to_block_after(unfollowed, 0.0);
  const double high0 = hand_to_block_after(unfollowed, 0.03);
  INFO("from where the hand started: " << low0 << " m and " << high0 << " m from it");
  CHECK(high0 - low0 > 0.02);

  // motions.yaml says whom it follows; a name that is no entity is refused.
  LearnedModel m = s.learn(demos);
  save_model(m, dir / "model");
  const std::string text = test::read_text(dir / "model/motions.yaml");
  CHECK(text.find("follows: block_b") != std::string::npos);
  CHECK(load_model(dir / "model", p).motions[3].follows == "block_b");
  test::write_text(dir / "model/motions.yaml",
                   std::regex_replace(text, std::regex("follows: block_b"), "follows: block_x"));
  CHECK_THROWS_WITH(load_model(dir / "model", p),
                    Catch::Contains("motions.yaml:") && Catch::Contains("follows 'block_x'"));
}
