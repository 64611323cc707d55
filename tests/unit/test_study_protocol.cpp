// The study's protocol rules (issue 25, docs/study.md): the participant's own
// classifier tree runs; a tree missing an action of the task's action set is
// not built; the fallback is learned from a person, not from the robot's
// primitives; every change of a run is counted (propagated ones and retries
// included); the robot observes with the study's tracking noise.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <set>

#include "ilbert/study.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

int feature_index(const TaskModel& m, const std::string& name) {
  for (size_t i = 0; i < m.features.size(); ++i)
    if (m.features[i] == name) return static_cast<int>(i);
  FAIL("no feature " << name);
  return -1;
}

void set_range(ConditionSet& set, int feature, Range r) {
  Condition* c = nullptr;
  for (auto& x : set)
    if (x.feature == feature) c = &x;
  REQUIRE(c);
  c->range = r;
}

std::set<std::string> tree_actions(const LearnedModel& m) {
  std::set<std::string> out;
  for (const auto& n : m.tree.nodes)
    if (n.kind == NodeKind::Action) out.insert(n.action_name);
  return out;
}

RefinementReport refine(test::TrashSession& rig, const fs::path& model,
                        const std::string& scenario) {
  ModelStore store = ModelStore::open(model, rig.session.pipeline());
  auto teacher = rig.session.make_teacher("", scenario);
  Refiner refiner(rig.session, store, *teacher);
  ExecuteOptions eo;
  eo.scenario = scenario;
  eo.seed = 1;
  return refiner.execute(eo);
}

/// Every range change of the run's records (history.jsonl), counted as
/// Table 4 counts them: a check added to the tree, or a goal change mirroring
/// the same record's post change, is not a range change of its own.
int history_range_changes(const RefinementReport& r) {
  int n = 0;
  for (const auto& rec : r.records) {
    if (rec.resolution == "undo") continue;
    for (const auto& c : rec.changes) {
      if (c.before == c.after) continue;
      bool mirror = false;
      if (c.side == "goal")
        for (const auto& d : rec.changes)
          mirror = mirror || (d.side == "post" && d.feature == c.feature);
      n += !mirror;
    }
  }
  return n;
}

/// The value of `feature` where the first segment of `action` starts.
double at_start_of(const Demonstration& d, const std::string& action, const std::string& feature) {
  for (const auto& s : d.segments)
    if (s.action == action) return d.features.values(s.first, d.features.index(feature));
  FAIL(d.id << " shows no " << action);
  return 0;
}

}  // namespace

TEST_CASE("the participant's own classifier tree runs, even if it differs from the true labels'",
          "[study]") {
  test::TrashSession rig;
  test::TempDir dir("own-tree");
  // Two trees of one participant that differ: the classifier's lacks the
  // true labels' guard ranges (another participant's demonstrations).
  BuiltTree own;
  own.model = rig.learn(dir / "a", 3);
  own.lenient = true;
  const LearnedModel truth = rig.learn(dir / "b", 4);
  CHECK_FALSE(own.model->tree.same_shape(truth.tree));
  const BehaviorTree own_tree = own.model->tree;
  bool fallback_called = false;
  std::string used;
  const auto ran = tree_to_run(
      own,
      [&] {
        fallback_called = true;
        BuiltTree t;
        t.model = truth;
        return t;
      },
      used);
  REQUIRE(ran);
  CHECK(used == "classifier");
  CHECK_FALSE(fallback_called);
  CHECK(ran->tree.same_shape(own_tree));
  CHECK_FALSE(ran->tree.same_shape(truth.tree));

  // Without an own tree the fallback runs (never the true labels' tree).
  BuiltTree none;
  none.reason = "the tree has no move_to_trash (not demonstrated)";
  const auto fb = tree_to_run(
      none,
      [&] {
        fallback_called = true;
        BuiltTree t;
        t.model = truth;
        return t;
      },
      used);
  CHECK(fallback_called);
  CHECK(used == "fallback");
  REQUIRE(fb);
  const auto nothing = tree_to_run(
      none, [] { return BuiltTree{}; }, used);
  CHECK_FALSE(nothing);
  CHECK(used == "none");
}

TEST_CASE("a tree missing an action of the task's action set is not built", "[study]") {
  test::TrashSession rig;
  test::TempDir dir("missing-action");
  const StudySpec spec = study_spec(rig.session.pipeline(), *rig.registry);
  CHECK(spec.actions == std::vector<std::string>{"move_to_trash", "grasp_trash", "move_to_trashcan",
                                                 "release_trash"});
  // A participant whose hand started above the trash: Move-to-Trash is not
  // in their labels (the pipeline's hand_above_trash profile).
  DemoRequest req;
  req.out_dir = dir / "above";
  req.demos_per_participant = 3;
  req.seed = 2;
  req.profile = "hand_above_trash";
  const auto demos = rig.session.prepare_all(rig.session.make_demos(req));
  std::set<std::string> demonstrated;
  for (const auto& d : demos)
    for (const auto& s : d.segments) demonstrated.insert(s.action);
  REQUIRE(demonstrated.count("move_to_trash") == 0);
  const BuiltTree t = build_tree(rig.session, demos, spec.actions, demonstrated);
  INFO(t.reason);
  CHECK_FALSE(t.model);
  CHECK(t.lenient);  // the old criterion counted it as built
  CHECK(t.reason.find("move_to_trash") != std::string::npos);

  // The same participant's tree with every action shown is built.
  req.out_dir = dir / "full";
  req.profile = "";
  const auto full = rig.session.prepare_all(rig.session.make_demos(req));
  const BuiltTree ok = build_tree(rig.session, full, spec.actions, {});
  INFO(ok.reason);
  REQUIRE(ok.model);
  for (const auto& a : spec.actions) CHECK(tree_actions(*ok.model).count(a) == 1);
}

TEST_CASE("the fallback tree's demonstrations are a person's, not the robot's primitives",
          "[study]") {
  test::TrashSession rig;
  test::TempDir dir("fallback");
  const StudySpec spec = study_spec(rig.session.pipeline(), *rig.registry);
  CHECK(spec.fallback_profile == "humanlike");
  const Pipeline fb = fallback_pipeline(rig.session.pipeline(), spec);
  NoProgress quiet;
  Session person(fb, *rig.registry, quiet);
  DemoRequest req;
  req.out_dir = dir / "person";
  req.demos_per_participant = 3;
  req.profile = spec.fallback_profile;
  DemoRequest robot = req;
  robot.out_dir = dir / "robot";
  robot.profile = "careful";  // performs the robot's primitives
  double person_z = 0, robot_z = 0;
  int n = 0;
  for (std::uint64_t seed : {1001, 1002, 1003}) {
    req.seed = robot.seed = seed;
    fs::remove_all(req.out_dir);
    fs::remove_all(robot.out_dir);
    const auto a = person.prepare_all(person.make_demos(req));
    const auto b = rig.session.prepare_all(rig.session.make_demos(robot));
    REQUIRE(a.size() == 3);
    REQUIRE(b.size() == 3);
    for (std::size_t k = 0; k < a.size(); ++k) {
      // No imperfection: every demonstration shows the task's four actions once.
      std::vector<std::string> seq;
      for (const auto& s : a[k].segments) seq.push_back(s.action);
      CHECK(seq == spec.actions);
      // Released where a person lets go, lower than the robot's primitive.
      person_z += at_start_of(a[k], "release_trash", "dis_z_trash_trashcan");
      robot_z += at_start_of(b[k], "release_trash", "dis_z_trash_trashcan");
      ++n;
    }
  }
  person_z /= n;
  robot_z /= n;
  INFO("release height above the can: person " << person_z << " m, robot " << robot_z << " m");
  CHECK(robot_z - person_z > 0.02);  // measured: 0.05 m lower
  // And the fallback is learned from them: a built tree.
  const BuiltTree t = fallback_tree(rig.session.pipeline(), *rig.registry, spec, dir / "fb", 1001);
  INFO(t.reason);
  CHECK(t.model);
}

TEST_CASE("propagated changes and retries appear in the counts of a run", "[study][refinement]") {
  // On the trash pipeline's earlier learner settings: its move_to_trash
  // has a pre-condition on the trash's place (support/trash_session.hpp).
  test::TrashSession rig(test::trash_pipeline_earlier_learner());
  {
    // Beyond the shown area: Move-to-Trash's guard is widened, and Alg. 1's
    // adjacency step widens Grasp-Trash's pre-condition after it.
    test::TempDir dir("propagated");
    save_model(rig.learn(dir / "recordings", 2), dir / "model");
    const RefinementReport r = refine(rig, dir / "model", "trash_outside_area");
    CHECK(r.execution.success);
    CHECK(r.table.propagated_total > 0);
    int cells = 0;
    for (const auto* c : {&r.table.propagated, &r.table.propagated_post})
      for (const auto& [action, features] : *c)
        for (const auto& [feature, n] : features) cells += n;
    CHECK(cells == r.table.propagated_total);
    // Every range change in the history is in the totals, and no more.
    CHECK(history_range_changes(r) == r.table.pre_total + r.table.post_total);
    CHECK(r.table.total() == r.table.pre_total + r.table.post_total + r.table.retries_total);
  }
  {
    // A grasp that stops half-closed (test_refinement_livelock.cpp): "did
    // Grasp-Trash succeed? no", and it runs again: a retry, counted.
    test::TempDir dir("retry");
    LearnedModel m = rig.learn(dir / "recordings", 1);
    TaskModel& t = m.model;
    const int fingers = feature_index(t, "dis_fingers");
    set_range(t.find_action("grasp_trash")->post, fingers, Range{0.075, 0.085});
    set_range(t.find_action("move_to_trashcan")->pre, fingers, Range{0.075, 0.085});
    for (auto& c : t.find_action("move_to_trash")->pre)
      if (c.feature == fingers) c.range.lo = 0.075;
    m.tree = rig.session.planner().build(t);
    save_model(m, dir / "model");
    const RefinementReport r = refine(rig, dir / "model", "");
    CHECK(r.execution.success);
    int retries = 0;
    for (const auto& rec : r.records) retries += rec.resolution == "retry";
    REQUIRE(retries > 0);
    CHECK(r.table.retries_total == retries);
    int per_action = 0;
    for (const auto& [action, n] : r.table.retries) per_action += n;
    CHECK(per_action == retries);
    CHECK(r.table.total() >= retries);
    CHECK(history_range_changes(r) == r.table.pre_total + r.table.post_total);
  }
}

TEST_CASE("the study's robot observes with tracking noise; the block's errors name their line",
          "[study]") {
  test::TrashSession rig;
  const StudySpec spec = study_spec(rig.session.pipeline(), *rig.registry);
  CHECK(spec.robot_observation_noise == Approx(0.002));
  const Pipeline run = study_run_pipeline(rig.session.pipeline(), spec);
  REQUIRE(run.stage("backend"));
  CHECK(run.stage("backend")->params["observation_noise"].as<double>() == Approx(0.002));
  // The task's own pipeline is not changed, nor by the fallback's params.
  const StageSpec* own = rig.session.pipeline().stage("backend");
  CHECK_FALSE(YAML::Node(own->params)["observation_noise"].IsDefined());
  const Pipeline fb = fallback_pipeline(rig.session.pipeline(), spec);
  CHECK(fb.stage("demos")->params["humanlike"].IsDefined());
  CHECK_FALSE(YAML::Node(rig.session.pipeline().stage("demos")->params)["humanlike"].IsDefined());
  // Two observations of a still robot differ by the noise.
  NoProgress quiet;
  Session noisy(run, *rig.registry, quiet);
  auto backend = noisy.make_backend("");
  backend->reset(7);
  const auto a = backend->observe({"trash"}), b = backend->observe({"trash"});
  const double d = (a.poses[0].position - b.poses[0].position).norm();
  CHECK(d > 0);
  CHECK(d < 0.05);
}

TEST_CASE("Figure 10's trials start where the refined tree does the task and meet the disturbance",
          "[study][reactivity]") {
  test::TrashSession rig;
  test::TempDir dir("reactivity");
  StudySpec spec = study_spec(rig.session.pipeline(), *rig.registry);
  REQUIRE(spec.reactivity_scenario == "reactivity_drop");
  spec.extension_scenario.clear();  // not measured here
  spec.reactivity_trials = 2;
  const LearnedModel m = rig.learn(dir / "recordings", 1);
  ParticipantResult out;
  run_participant(rig.session, spec, m, dir / "p", 7, out);
  REQUIRE(out.reactivity.size() == 2);
  const LearnedModel refined =
      ModelStore::open(dir / "p" / "model", rig.session.pipeline()).model();
  std::set<std::uint64_t> starts;
  for (const auto& t : out.reactivity) {
    INFO("start " << t.start_seed << ", " << t.draws << " drawn");
    REQUIRE(t.handled);
    CHECK(t.draws >= 1);
    CHECK(t.draws <= kReactivityDraws);
    starts.insert(t.start_seed);
    // The start it ran from is one the refined tree does the task from ...
    ExecuteOptions plain;
    plain.seed = t.start_seed;
    const ExecutionReport undisturbed = rig.session.execute(refined, plain);
    CHECK(undisturbed.success);
    CHECK(undisturbed.disturbances.empty());
    // ... and the trash is taken out of the gripper while it carries.
    ExecuteOptions eo;
    eo.scenario = spec.reactivity_scenario;
    eo.seed = t.start_seed;
    const ExecutionReport disturbed = rig.session.execute(refined, eo);
    REQUIRE(disturbed.disturbances.size() == 1);
    CHECK(disturbed.disturbances[0].find("during move_to_trashcan") != std::string::npos);
    CHECK(t.reached);
    CHECK(t.done == disturbed.success);
    if (t.done)  // the tree went back for the trash
      CHECK(std::count(disturbed.actions_started.begin(), disturbed.actions_started.end(),
                       "move_to_trash") >= 2);
  }
  CHECK(starts.size() == 2);  // each trial its own start
}

TEST_CASE("Figure 10 counts done among the trials that reached the disturbance", "[study]") {
  StudyResults r;
  r.task = "t";
  r.participants = 3;
  r.reactivity_scenario = "drop";
  r.reactivity_trials = 1;
  r.classifier = "svm_poly3";
  r.models = {"svm_poly3"};
  for (int k = 0; k < 3; ++k) {
    ParticipantResult p;
    p.index = k;
    p.id = "p0" + std::to_string(k + 1);
    ReactivityTrial t;
    t.draws = k == 2 ? kReactivityDraws : 1;
    t.handled = k < 2;   // p03: no start the tree handles
    t.reached = k == 0;  // p02: the disturbance never happened
    t.done = k < 2;      // p02 done, but not a reaction to anything
    p.reactivity.push_back(t);
    r.rows.push_back(p);
  }
  const std::string md = study_markdown(r);
  INFO(md);
  CHECK(md.find("such a start for 2/3 trials, the disturbance reached in 1/3, **1/1** of those "
                "done") != std::string::npos);
  CHECK(md.find("| p02 |") != std::string::npos);
  CHECK(md.find("not reached") != std::string::npos);
  CHECK(md.find("no start handled") != std::string::npos);
}

TEST_CASE("Table 2 adds the paper's 20 demonstrations of the task and 22 with the lid on the can",
          "[study]") {
  test::TrashSession rig;
  test::TempDir dir("table2");
  const StudySpec spec = study_spec(rig.session.pipeline(), *rig.registry);
  REQUIRE(spec.extended.size() == 2);
  std::vector<int> demos;
  for (const auto& g : spec.extended) demos.push_back(g.participants * g.demos_per_participant);
  CHECK(demos == std::vector<int>{20, 22});  // §4.3.1
  for (std::size_t g = 0; g < spec.extended.size(); ++g) {
    NoProgress quiet;
    Session people(extended_pipeline(rig.session.pipeline(), spec.extended[g]), *rig.registry,
                   quiet);
    DemoRequest req;
    req.out_dir = dir / ("group" + std::to_string(g));
    req.participants = 1;
    req.demos_per_participant = 2;
    req.seed = 3;
    req.profile = spec.profile;
    const auto shown = people.prepare_all(people.make_demos(req));
    REQUIRE(shown.size() == 2);
    for (const auto& d : shown) {
      INFO("group " << g << ": " << d.id);
      std::vector<std::string> seq;
      for (const auto& s : d.segments) seq.push_back(s.action);
      // The demonstrator shows the extra actions from the unseen start.
      const bool lid = std::find(seq.begin(), seq.end(), "move_to_lid") != seq.end();
      CHECK(lid == (g == 1));
      CHECK(seq.back() == "release_trash");
      // Participant ids of the group's own, apart from the base cohort's p01...
      CHECK(d.id.rfind(g == 0 ? "e" : "l", 0) == 0);
      // The lid group starts with the lid on the can: the lid close above it.
      const int f = d.features.index("dis_xy_trashcan_lid");
      REQUIRE(f >= 0);
      if (g == 1) CHECK(d.features.values(0, f) < 0.05);
      if (g == 0) CHECK(d.features.values(0, f) > 0.05);
    }
  }
}
