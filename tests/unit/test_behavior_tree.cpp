// The BT runtime: BehaviorTree.CPP 4 node semantics, reactivity (paper
// §4.3.5), the tick report, validation.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "ilbert/behavior_tree.hpp"
#include "ilbert/error.hpp"

using namespace ilbert;

namespace {

// Each action runs for `duration` updates after start, then succeeds (or
// fails) and writes its effect into the feature vector. Records every call.
class ScriptedRunner : public ActionRunner {
 public:
  struct Script {
    int duration = 0;  // updates returning Running before completion
    Status outcome = Status::Success;
    std::vector<std::pair<int, double>> effect;  // feature := value on success
  };
  std::map<int, Script> scripts;
  std::vector<double>* world = nullptr;
  std::vector<std::string> log;
  std::map<int, int> progress;

  Status start(int a) override {
    log.push_back("start " + std::to_string(a));
    progress[a] = 0;
    return advance(a);
  }
  Status update(int a) override {
    log.push_back("update " + std::to_string(a));
    return advance(a);
  }
  void halt(int a) override { log.push_back("halt " + std::to_string(a)); }

 private:
  Status advance(int a) {
    const Script& s = scripts[a];
    if (progress[a]++ < s.duration) return Status::Running;
    if (s.outcome == Status::Success && world)
      for (auto [f, v] : s.effect) (*world)[static_cast<std::size_t>(f)] = v;
    return s.outcome;
  }
};

Condition cond(int f, double lo, double hi) { return Condition{f, Range{lo, hi}}; }

}  // namespace

TEST_CASE("Sequence resumes at its running child; ReactiveSequence re-checks earlier children",
          "[bt]") {
  BehaviorTree t;
  NodeId c = t.add_condition(cond(0, 0.0, 1.0), "x");
  NodeId a = t.add_action(0, "act");
  ScriptedRunner r;
  r.scripts[0] = {2, Status::Success, {}};
  std::vector<double> f{0.5};

  SECTION("Sequence does not re-tick the condition while the action runs") {
    t.root = t.add_control(NodeKind::Sequence, {c, a});
    TreeExecutor ex(t, 1);
    REQUIRE(ex.tick(f.data(), r) == Status::Running);
    CHECK(ex.last_tick().visited == 3);  // the sequence, its condition, its action
    f[0] = 5.0;  // condition would now fail, but Sequence does not look again
    REQUIRE(ex.tick(f.data(), r) == Status::Running);
    CHECK(ex.last_tick().visited == 2);  // resumed at the action
    REQUIRE(ex.tick(f.data(), r) == Status::Success);
    CHECK(r.log == std::vector<std::string>{"start 0", "update 0", "update 0"});
  }
  SECTION("ReactiveSequence halts the action the tick its pre-condition stops holding") {
    t.root = t.add_control(NodeKind::ReactiveSequence, {c, a});
    TreeExecutor ex(t, 1);
    REQUIRE(ex.tick(f.data(), r) == Status::Running);
    CHECK(ex.last_tick().running_action == 0);
    CHECK(ex.status(a) == Status::Running);
    f[0] = 5.0;
    REQUIRE(ex.tick(f.data(), r) == Status::Failure);
    CHECK(ex.last_tick().visited == 2);  // stopped at the failing condition
    CHECK(r.log == std::vector<std::string>{"start 0", "halt 0"});
    CHECK(ex.last_tick().halted == std::vector<NodeId>{a});
    CHECK(ex.last_tick().failed_condition == c);
    CHECK(ex.last_tick().running_action == -1);
    CHECK(ex.status(a) == Status::Idle);
    // The next tick starts the action afresh once the condition holds again.
    f[0] = 0.2;
    REQUIRE(ex.tick(f.data(), r) == Status::Running);
    CHECK(r.log.back() == "start 0");
  }
}

TEST_CASE("ReactiveFallback halts its running child when the first child starts to succeed",
          "[bt]") {
  BehaviorTree t;
  NodeId post = t.add_condition(cond(0, 0.9, 1.0), "x");
  NodeId a = t.add_action(3, "act");
  t.root = t.add_control(NodeKind::ReactiveFallback, {post, a});
  ScriptedRunner r;
  r.scripts[3] = {10, Status::Success, {}};
  std::vector<double> f{0.0};
  TreeExecutor ex(t, 1);
  REQUIRE(ex.tick(f.data(), r) == Status::Running);
  REQUIRE(ex.tick(f.data(), r) == Status::Running);
  f[0] = 0.95;  // achieved by someone else
  REQUIRE(ex.tick(f.data(), r) == Status::Success);
  CHECK(r.log == std::vector<std::string>{"start 3", "update 3", "halt 3"});
}

TEST_CASE("Fallback tries children in order and resumes at the running one", "[bt]") {
  BehaviorTree t;
  NodeId a0 = t.add_action(0, "a0");
  NodeId a1 = t.add_action(1, "a1");
  t.root = t.add_control(NodeKind::Fallback, {a0, a1});
  ScriptedRunner r;
  r.scripts[0] = {0, Status::Failure, {}};
  r.scripts[1] = {1, Status::Success, {}};
  std::vector<double> f{0.0};
  TreeExecutor ex(t, 1);
  REQUIRE(ex.tick(f.data(), r) == Status::Running);
  REQUIRE(ex.tick(f.data(), r) == Status::Success);
  CHECK(r.log == std::vector<std::string>{"start 0", "start 1", "update 1"});
  CHECK(ex.last_tick().succeeded_action == 1);
  CHECK(ex.status(a0) == Status::Idle);  // reset after the root completed
}

TEST_CASE("The tick report counts the nodes a tick visits", "[bt]") {
  // ? (post-condition, -> (pre-condition, action)): satisfied, the tick
  // stops at the post-condition; not, it walks to the action.
  BehaviorTree t;
  NodeId post = t.add_condition(cond(0, 0.9, 1.0), "f");
  NodeId pre = t.add_condition(cond(1, 0.0, 1.0), "g");
  NodeId act = t.add_action(0, "a");
  t.root = t.add_control(NodeKind::ReactiveFallback,
                         {post, t.add_control(NodeKind::Sequence, {pre, act})});
  ScriptedRunner r;
  r.scripts[0] = {5, Status::Success, {}};
  TreeExecutor ex(t, 2);
  std::vector<double> done{0.95, 0.5}, todo{0.0, 0.5};
  ex.tick(done.data(), r);
  CHECK(ex.last_tick().visited == 2);
  ex.tick(todo.data(), r);
  CHECK(ex.last_tick().visited == 5);
}

TEST_CASE("Inverter swaps Success and Failure and passes Running", "[bt]") {
  BehaviorTree t;
  NodeId c = t.add_condition(cond(0, 0.0, 1.0), "x");
  t.root = t.add_control(NodeKind::Inverter, {c});
  ScriptedRunner r;
  std::vector<double> f{0.5};
  TreeExecutor ex(t, 1);
  CHECK(ex.tick(f.data(), r) == Status::Failure);
  f[0] = 2.0;
  CHECK(ex.tick(f.data(), r) == Status::Success);
}

TEST_CASE("A missing measurement (NaN) never satisfies a RangeCondition", "[bt]") {
  BehaviorTree t;
  t.root = t.add_condition(cond(0, -INFINITY, INFINITY), "x");
  ScriptedRunner r;
  std::vector<double> f{std::nan("")};
  TreeExecutor ex(t, 1);
  CHECK(ex.tick(f.data(), r) == Status::Failure);
  CHECK(ex.last_tick().failed_condition == t.root);
}

TEST_CASE("Strict mode rejects a second RUNNING child of a reactive node, like BT.CPP", "[bt]") {
  // ReactiveSequence(a0, a1): a0 runs, succeeds, then a1 returns Running
  // while a0 is still recorded as the running child: BT.CPP's issue #573.
  BehaviorTree t;
  NodeId a0 = t.add_action(0, "a0");
  NodeId a1 = t.add_action(1, "a1");
  t.root = t.add_control(NodeKind::ReactiveSequence, {a0, a1});
  ScriptedRunner r;
  r.scripts[0] = {1, Status::Success, {}};
  r.scripts[1] = {5, Status::Success, {}};
  std::vector<double> f{0.0};
  TreeExecutor ex(t, 1);
  REQUIRE(ex.tick(f.data(), r) == Status::Running);
  CHECK_THROWS_AS(ex.tick(f.data(), r), LogicError);

  TreeExecutor lax(t, 1);
  lax.set_strict(false);
  ScriptedRunner r2;
  r2.scripts = r.scripts;
  REQUIRE(lax.tick(f.data(), r2) == Status::Running);
  REQUIRE(lax.tick(f.data(), r2) == Status::Running);
  CHECK(lax.last_tick().running_action == 1);
}

namespace {
// The planner's shape for two actions: pick (pre: near, post: held) needs
// reach (post: near).
//   Sequence root
//     ReactiveFallback [subtree pick]
//       held                          (post of pick)
//       Sequence
//         ReactiveFallback [subtree reach]
//           near                      (post of reach)
//           ReactiveSequence(reach guard: free, reach)
//         ReactiveSequence(pick guard: near, free, pick)
//     held                            (goal)
struct PickTree {
  BehaviorTree t;
  NodeId held_post, near_post, free_pre_reach, near_pre_pick, free_pre_pick, goal, reach_node,
      pick_node, pick_sub, reach_sub;
  PickTree() {
    // features: 0 distance to object, 1 gripper closed (0/1), 2 obstacle free (0/1)
    held_post = t.add_condition(cond(1, 0.5, 1.0), "closed");
    near_post = t.add_condition(cond(0, 0.0, 0.05), "dist");
    free_pre_reach = t.add_condition(cond(2, 0.5, 1.0), "free");
    reach_node = t.add_action(0, "reach");
    NodeId reach_guard = t.add_control(NodeKind::ReactiveSequence, {free_pre_reach, reach_node});
    reach_sub = t.add_control(NodeKind::ReactiveFallback, {near_post, reach_guard});
    near_pre_pick = t.add_condition(cond(0, 0.0, 0.06), "dist");
    free_pre_pick = t.add_condition(cond(2, 0.5, 1.0), "free");
    pick_node = t.add_action(1, "pick");
    NodeId pick_guard =
        t.add_control(NodeKind::ReactiveSequence, {near_pre_pick, free_pre_pick, pick_node});
    NodeId achievers = t.add_control(NodeKind::Sequence, {reach_sub, pick_guard});
    pick_sub = t.add_control(NodeKind::ReactiveFallback, {held_post, achievers});
    goal = t.add_condition(cond(1, 0.5, 1.0), "closed");
    t.root = t.add_control(NodeKind::Sequence, {pick_sub, goal});
  }
};
}  // namespace

TEST_CASE("classify_conditions names pre, post and goal conditions of the planner's shape",
          "[bt]") {
  PickTree p;
  auto ctx = classify_conditions(p.t);
  auto role = [&](NodeId id) { return ctx[static_cast<std::size_t>(id)]; };
  CHECK(role(p.held_post).role == ConditionRole::Post);
  CHECK(role(p.held_post).action == 1);
  CHECK(role(p.near_post).role == ConditionRole::Post);
  CHECK(role(p.near_post).action == 0);
  CHECK(role(p.near_post).subtree == p.reach_sub);
  CHECK(role(p.free_pre_reach).role == ConditionRole::Pre);
  CHECK(role(p.free_pre_reach).action == 0);
  CHECK(role(p.near_pre_pick).role == ConditionRole::Pre);
  CHECK(role(p.near_pre_pick).action == 1);
  CHECK(role(p.near_pre_pick).subtree == p.pick_sub);
  CHECK(role(p.goal).role == ConditionRole::Goal);
  CHECK(subtree_action(p.t, p.pick_sub) == 1);
  CHECK(subtree_action(p.t, p.reach_sub) == 0);
  CHECK(subtree_action(p.t, p.t.root) == -1);
}

TEST_CASE("A reactive planner-shaped tree recovers when an earlier effect is undone (Figure 10)",
          "[bt]") {
  PickTree p;
  ScriptedRunner r;
  std::vector<double> world{0.5, 0.0, 1.0};
  r.world = &world;
  r.scripts[0] = {3, Status::Success, {{0, 0.01}}};  // reach: 3 ticks, then near
  r.scripts[1] = {3, Status::Success, {{1, 1.0}}};   // pick: 3 ticks, then closed
  TreeExecutor ex(p.t, 3);
  std::vector<int> running;
  for (int i = 0; i < 5; ++i) {
    REQUIRE(ex.tick(world.data(), r) == Status::Running);
    running.push_back(ex.last_tick().running_action);
  }
  // reach succeeded on its 4th tick (start + 3 updates), where pick started.
  CHECK(running == std::vector<int>{0, 0, 0, 1, 1});
  CHECK(ex.last_tick().succeeded_action == -1);
  // Someone moves the object away while pick runs: pick's pre-condition
  // fails on this very tick, pick is halted, the root fails.
  world[0] = 0.5;
  REQUIRE(ex.tick(world.data(), r) == Status::Failure);
  CHECK(ex.last_tick().halted == std::vector<NodeId>{p.pick_node});
  CHECK(ex.last_tick().failed_condition == p.near_pre_pick);
  CHECK(ex.last_tick().failed_context.role == ConditionRole::Pre);
  CHECK(ex.last_tick().failed_context.action == 1);
  // The next tick goes back to reach.
  REQUIRE(ex.tick(world.data(), r) == Status::Running);
  CHECK(ex.last_tick().running_action == 0);
  // And the run completes.
  Status s = Status::Running;
  for (int i = 0; i < 20 && s == Status::Running; ++i) s = ex.tick(world.data(), r);
  CHECK(s == Status::Success);
  CHECK(world[1] == 1.0);
}

TEST_CASE("run_tree ticks at the given rate until the root succeeds", "[bt]") {
  PickTree p;
  ScriptedRunner r;
  std::vector<double> world{0.5, 0.0, 1.0};
  r.world = &world;
  r.scripts[0] = {2, Status::Success, {{0, 0.01}}};
  r.scripts[1] = {2, Status::Success, {{1, 1.0}}};
  TreeExecutor ex(p.t, 3, 10.0);
  double time = 0;
  long reports = 0;
  RunOptions opt;
  opt.tick_hz = 10.0;
  RunResult res = run_tree(
      ex, r, 3, [&](double* f) { std::copy(world.begin(), world.end(), f); },
      [&](double dt) { time += dt; }, opt, [&](const TickReport&) { ++reports; });
  CHECK(res.status == Status::Success);
  // Features are observed before each tick, so an effect written by an
  // action during tick k is seen on tick k+1: reach succeeds on tick 3 but
  // pick's guard still sees the old distance and the root fails; tick 4
  // starts pick, it succeeds on tick 6 while the goal still sees "open",
  // and tick 7 finds the goal holding.
  CHECK(res.ticks == 7);
  CHECK(reports == 7);
  CHECK(time == Approx(0.6));  // the world is stepped after every tick but the last

  opt.max_ticks = 2;
  TreeExecutor ex2(p.t, 3, 10.0);
  world = {0.5, 0.0, 1.0};
  RunResult cut = run_tree(
      ex2, r, 3, [&](double* f) { std::copy(world.begin(), world.end(), f); }, [](double) {}, opt);
  CHECK(cut.status == Status::Running);
  CHECK(r.log.back() == "halt 0");  // out of ticks: the running action is halted
}

TEST_CASE("validate rejects malformed trees", "[bt]") {
  BehaviorTree t;
  CHECK_THROWS_AS(t.validate(), LogicError);  // no root
  NodeId c = t.add_condition(cond(0, 0, 1), "x");
  t.root = t.add_control(NodeKind::Sequence, {c, c});
  CHECK_THROWS_WITH(t.validate(), Catch::Contains("reached twice"));
  t.root = t.add_control(NodeKind::Inverter, {c, t.add_condition(cond(0, 0, 1), "x")});
  CHECK_THROWS_WITH(t.validate(), Catch::Contains("exactly one child"));
  t.root = t.add_control(NodeKind::Fallback, {});
  CHECK_THROWS_WITH(t.validate(), Catch::Contains("no children"));
  t.root = t.add_control(NodeKind::Sequence, {42});
  CHECK_THROWS_WITH(t.validate(), Catch::Contains("out of range"));
  t.node(c).children = {c};
  t.root = c;
  CHECK_THROWS_WITH(t.validate(), Catch::Contains("leaf"));
  // Executor checks bound indices.
  BehaviorTree u;
  u.root = u.add_condition(cond(3, 0, 1), "x");
  CHECK_THROWS_AS(TreeExecutor(u, 2), LogicError);
  BehaviorTree w;
  w.root = w.add_action(-1, "unbound");
  CHECK_THROWS_AS(TreeExecutor(w, 2), LogicError);
}

TEST_CASE("compacted drops unreachable nodes and keeps the shape", "[bt]") {
  PickTree p;
  p.t.add_condition(cond(0, 0, 1), "orphan");
  BehaviorTree c = p.t.compacted();
  CHECK(c.size() == p.t.size() - 1);
  CHECK(c.root == 0);
  CHECK(c.same_shape(p.t));
  CHECK_NOTHROW(c.validate());
  for (auto& n : c.nodes)
    if (n.kind == NodeKind::RangeCondition) {
      n.condition.range.hi = 7;
      break;
    }
  CHECK_FALSE(c.same_shape(p.t));
  // Another range on the same feature is the same structure (Figure 7A's
  // "= the true labels' tree"); another feature is not.
  CHECK(c.same_structure(p.t));
  for (auto& n : c.nodes)
    if (n.kind == NodeKind::RangeCondition) {
      n.condition.feature += 1;
      break;
    }
  CHECK_FALSE(c.same_structure(p.t));
}
