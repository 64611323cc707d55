// The refinement engine's livelock rule (docs/refinement.md): a tree that
// stays RUNNING while two actions take turns is asked about like a failure,
// and a productive run, however long an action runs or whether the tick
// goes back once after a disturbance, is not.
#include <catch2/catch.hpp>
#include <string>

#include "ilbert/refinement.hpp"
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

/// A careful participant's model (seed 1) as if their hand had closed less
/// than the robot's gripper and hesitated half-closed on the way to the
/// trash: Grasp-Trash's post-condition on the finger distance (and
/// Move-to-Trashcan's pre-condition, which Alg. 1 makes fit it) lies 2-3 cm
/// wider than where the gripper holds the trash, and Move-to-Trash accepts a
/// half-closed hand. The gripper stops closing as soon as that range holds,
/// before it has the trash; Move-to-Trashcan leaves with an empty hand, its
/// guard on the hand's distance to the trash fails by a hair, the tick goes
/// back to Move-to-Trash, which brings the hand back, and so on.
LearnedModel half_closed_grasp(test::TrashSession& rig, const fs::path& dir) {
  LearnedModel m = rig.learn(dir / "recordings", 1);
  TaskModel& t = m.model;
  const int fingers = feature_index(t, "dis_fingers");
  set_range(t.find_action("grasp_trash")->post, fingers, Range{0.075, 0.085});
  set_range(t.find_action("move_to_trashcan")->pre, fingers, Range{0.075, 0.085});
  for (auto& c : t.find_action("move_to_trash")->pre)
    if (c.feature == fingers) c.range.lo = 0.075;
  m.tree = rig.session.planner().build(t);
  save_model(m, dir / "model");
  return m;
}

RefinementReport refine(test::TrashSession& rig, const fs::path& model, RefineOptions options,
                        const std::string& scenario = "", long max_ticks = 0) {
  ModelStore store = ModelStore::open(model, rig.session.pipeline());
  auto teacher = rig.session.make_teacher("", scenario);
  Refiner refiner(rig.session, store, *teacher, options);
  ExecuteOptions eo;
  eo.scenario = scenario;
  eo.seed = 1;
  eo.max_ticks = max_ticks;
  return refiner.execute(eo);
}

bool livelock_asked(const RefinementReport& r) {
  for (const auto& rec : r.records)
    for (const auto& [q, a] : rec.dialogue)
      if (q.rfind("I keep going back to ", 0) == 0) return true;
  return false;
}

}  // namespace

TEST_CASE("a tree taking turns between two actions is asked about, and the task is then done",
          "[refinement][livelock]") {
  // The trash pipeline on its earlier learner settings: the case is built on
  // the tree they give (support/trash_session.hpp).
  test::TrashSession rig(test::trash_pipeline_earlier_learner());
  test::TempDir dir("livelock");
  half_closed_grasp(rig, dir.path());

  // Without the rule: the tree never fails for a second, so nothing is
  // asked until the ticks run out.
  fs::copy(dir / "model", dir / "without", fs::copy_options::recursive);
  RefineOptions off;
  off.livelock_returns = 0;
  const RefinementReport before = refine(rig, dir / "without", off, "", 1500);
  CHECK_FALSE(before.execution.success);
  CHECK(before.execution.status == Status::Running);
  CHECK(before.questions == 0);
  CHECK(before.execution.actions_started.size() > 20);  // the two actions took turns

  // With it: the guard the cycle breaks on is asked about. The user sees
  // the hand at the trash, empty: Grasp-Trash, not Move-to-Trashcan. By the
  // tree Grasp-Trash is done (its post-condition check holds), so it runs
  // again, now holding the trash, and the run goes on to the end.
  const RefinementReport after = refine(rig, dir / "model", RefineOptions{});
  CHECK(after.execution.success);
  REQUIRE_FALSE(after.records.empty());
  const RefinementRecord& first = after.records.front();
  REQUIRE_FALSE(first.dialogue.empty());
  CHECK(first.dialogue.front().first.rfind("I keep going back to move_to_trash", 0) == 0);
  CHECK(first.dialogue.front().second == "no");
  CHECK(first.failed_feature == "dis_hand_trash");
  CHECK(first.resolution == "retry");
  // In the history like every refinement: the model folder replays it.
  ModelStore store = ModelStore::open(dir / "model", rig.session.pipeline());
  REQUIRE(store.history().size() == after.records.size());
  CHECK(store.history().front().dialogue == first.dialogue);

  // The window is the rule's: returns spread wider than it are no livelock.
  fs::remove_all(dir / "model");
  half_closed_grasp(rig, dir.path());
  RefineOptions narrow;
  narrow.livelock_s = 0.1;
  const RefinementReport wide = refine(rig, dir / "model", narrow, "", 1500);
  CHECK_FALSE(livelock_asked(wide));
  CHECK(wide.questions == 0);
}

TEST_CASE("a long productive action and a single going back after a disturbance are no livelock",
          "[refinement][livelock]") {
  test::TrashSession rig;
  for (const std::string scenario : {"trash_outside_area", "reactivity_drop"}) {
    test::TempDir dir("no_livelock");
    save_model(rig.learn(dir / "recordings", 2), dir / "model");
    fs::copy(dir / "model", dir / "without", fs::copy_options::recursive);
    RefineOptions off;
    off.livelock_returns = 0;
    const RefinementReport plain = refine(rig, dir / "without", off, scenario);
    const RefinementReport ruled = refine(rig, dir / "model", RefineOptions{}, scenario);
    INFO(scenario);
    CHECK(ruled.execution.success);
    CHECK_FALSE(livelock_asked(ruled));
    // The rule changes nothing in these runs: the same questions, the same end.
    CHECK(ruled.questions == plain.questions);
    CHECK(ruled.records.size() == plain.records.size());
    CHECK(ruled.execution.ticks == plain.execution.ticks);
  }
}
