// Algorithm 2 (paper §3.2.2): the trash tree of Figure 6A, conflicts, errors,
// growing at a failed condition (§3.3.3), and the extension's effect on how
// many trees can be built (§4.3.2).
#include <algorithm>
#include <catch2/catch.hpp>
#include <map>

#include "backchaining/backchaining.hpp"
#include "ilbert/planner.hpp"
#include "ilbert_conditions/condition_learning.hpp"
#include "support/trash_features.hpp"

using namespace ilbert;
using namespace ilbert::backchain;

namespace {

// A world that is just the feature vector: each action runs `duration`
// updates, then sets its post-condition features to the middle of their ranges.
class ModelWorld : public ActionRunner {
 public:
  ModelWorld(const TaskModel& m, std::vector<double> start)
      : model(m), features(std::move(start)) {}
  const TaskModel& model;
  std::vector<double> features;
  std::vector<std::string> started;
  std::vector<std::string> halted;
  std::map<int, int> progress;
  int duration = 2;

  Status start(int a) override {
    started.push_back(model.actions[static_cast<std::size_t>(a)].name);
    progress[a] = 0;
    return update(a);
  }
  Status update(int a) override {
    if (progress[a]++ < duration) return Status::Running;
    for (const auto& c : model.actions[static_cast<std::size_t>(a)].post)
      features[static_cast<std::size_t>(c.feature)] = 0.5 * (c.range.lo + c.range.hi);
    return Status::Success;
  }
  void halt(int a) override { halted.push_back(model.actions[static_cast<std::size_t>(a)].name); }
};

std::vector<double> middle_of(const ConditionSet& set, int features) {
  std::vector<double> v(static_cast<std::size_t>(features), 0.0);
  for (const auto& c : set)
    v[static_cast<std::size_t>(c.feature)] = 0.5 * (c.range.lo + c.range.hi);
  return v;
}

Status run(const BehaviorTree& tree, ModelWorld& world, int max_ticks = 200) {
  TreeExecutor ex(tree, static_cast<int>(world.features.size()));
  for (int i = 0; i < max_ticks; ++i) {
    const std::vector<double> seen = world.features;  // observed before the tick
    const Status s = ex.tick(seen.data(), world);
    if (s == Status::Success) return s;
  }
  return Status::Running;
}

// The action subtrees (ReactiveFallbacks) directly in the achievers
// sequence in front of `action`'s guard, by action name; "" = the goal.
std::vector<std::string> achievers_before(const BehaviorTree& t, const std::string& action) {
  for (NodeId id : t.preorder()) {
    const BtNode& n = t.node(id);
    if (n.kind != NodeKind::Sequence || n.children.empty()) continue;
    const BtNode& guard = t.node(n.children.back());
    if (guard.children.empty()) continue;
    const BtNode& last = t.node(guard.children.back());
    const bool match = action.empty() ? guard.name == "goal"
                                      : last.kind == NodeKind::Action && last.action_name == action;
    if (!match) continue;
    std::vector<std::string> out;
    for (NodeId k : n.children)
      if (t.node(k).kind == NodeKind::ReactiveFallback) out.push_back(t.node(k).name);
    return out;
  }
  return {};
}

int count_actions(const BehaviorTree& t, const std::string& name) {
  int n = 0;
  for (NodeId id : t.preorder())
    n += t.node(id).kind == NodeKind::Action && t.node(id).action_name == name ? 1 : 0;
  return n;
}

TaskModel trash_model(std::uint64_t seed = 100) {
  return conditions::ConditionLearning(testing::paper_params())
      .learn(testing::make_trash_demos(3, seed));
}

}  // namespace

TEST_CASE("trash task: the learned tree has the shape of Figure 6A", "[backchaining]") {
  const TaskModel m = trash_model();
  Backchainer planner;
  const BehaviorTree t = planner.build(m);
  REQUIRE_NOTHROW(t.validate());
  for (const auto& a : testing::trash_action_names()) CHECK(count_actions(t, a) == 1);
  // Root: RequestFeatures, the release subtree, then the goal check.
  const BtNode& root = t.node(t.root);
  REQUIRE(root.kind == NodeKind::Sequence);
  REQUIRE(root.children.size() == 3);
  CHECK(t.node(root.children[0]).kind == NodeKind::RequestFeatures);
  CHECK(t.node(root.children[2]).name == "goal");
  CHECK(achievers_before(t, "") == std::vector<std::string>{"release_trash"});
  // Each action as Fallback(post-conditions, Sequence(achievers, pre-conditions + action)).
  CHECK(achievers_before(t, "release_trash") == std::vector<std::string>{"move_to_trashcan"});
  CHECK(achievers_before(t, "move_to_trashcan") ==
        std::vector<std::string>{"move_to_trash", "grasp_trash"});
  CHECK(achievers_before(t, "move_to_trash").empty());
  CHECK(reactive_violations(t).empty());  // loads and runs in BT.CPP 4
  for (const auto& s : m.starts) CHECK(planner.simulate(t, m, s) == Status::Success);
  // Every pre-condition of every action is in its guard (reactivity, §4.3.5).
  auto ctx = classify_conditions(t);
  std::map<int, int> pre_count;
  for (NodeId id : t.preorder())
    if (ctx[static_cast<std::size_t>(id)].role == ConditionRole::Pre)
      ++pre_count[ctx[static_cast<std::size_t>(id)].action];
  for (int a = 0; a < 4; ++a) CHECK(pre_count[a] == 6);
}

TEST_CASE("trash task: the tree ticks to SUCCESS from every S(d) and reacts like Figure 10",
          "[backchaining]") {
  const TaskModel m = trash_model();
  const BehaviorTree t = Backchainer().build(m);
  const int K = static_cast<int>(m.features.size());
  for (const auto& s : m.starts) {
    ModelWorld world(m, middle_of(s, K));
    CHECK(run(t, world) == Status::Success);
    CHECK(world.started == m.sequences.front());  // the demonstrated order
    CHECK(world.halted.empty());
  }
  // The trash is taken out of the gripper while moving to the trashcan:
  // move_to_trashcan is halted that tick and move_to_trash runs next.
  ModelWorld world(m, middle_of(m.starts[0], K));
  TreeExecutor ex(t, K);
  const int mtc = m.action_index("move_to_trashcan");
  const int mtt = m.action_index("move_to_trash");
  int ticks = 0;
  while (ex.last_tick().running_action != mtc && ticks++ < 100) {
    const auto seen = world.features;
    ex.tick(seen.data(), world);
  }
  REQUIRE(ex.last_tick().running_action == mtc);
  world.features = middle_of(m.starts[0], K);  // the trash is back at its start, the hand open
  auto seen = world.features;
  CHECK(ex.tick(seen.data(), world) == Status::Failure);
  CHECK(world.halted == std::vector<std::string>{"move_to_trashcan"});
  CHECK(ex.last_tick().failed_context.role == ConditionRole::Pre);
  CHECK(ex.last_tick().failed_context.action == mtc);
  seen = world.features;
  ex.tick(seen.data(), world);
  CHECK(ex.last_tick().running_action == mtt);
}

namespace {
// Two binary features A (0) and B (1); set_a makes A = 1; set_b makes B = 1
// but knocks A back to 0 (an action that undoes an earlier-satisfied
// condition). Goal: A and B.
TaskModel conflict_model(bool set_a_undoes_b) {
  TaskModel m;
  m.features = {"A", "B"};
  const Range any{-1, 2}, one{0.9, 1.1}, zero{-0.1, 0.1};
  ActionModel set_a{"set_a", {{0, any}, {1, any}}, {{0, one}}};
  if (set_a_undoes_b) set_a.post.push_back({1, zero});
  ActionModel set_b{"set_b", {{0, any}, {1, any}}, {{0, zero}, {1, one}}};
  m.actions = {set_a, set_b};
  m.starts = {{{0, zero}, {1, zero}}};
  m.goal = {{0, one}, {1, one}};
  m.sequences = {{"set_a", "set_b"}};
  return m;
}
}  // namespace

TEST_CASE("a conflict is resolved by moving the conflicting subtree left", "[backchaining]") {
  const TaskModel m = conflict_model(false);
  Backchainer planner;
  const BehaviorTree t = planner.build(m);
  // Naively: set_a, then set_b (for B) undoes A. Moved left: set_b first.
  CHECK(achievers_before(t, "") == std::vector<std::string>{"set_b", "set_a"});
  CHECK(planner.stats().conflicts_resolved == 1);
  CHECK(planner.simulate(t, m, m.starts[0]) == Status::Success);
  ModelWorld world(m, {0.0, 0.0});
  CHECK(run(t, world) == Status::Success);
  CHECK(world.started == std::vector<std::string>{"set_b", "set_a"});

  // Without conflict resolution the naive order would fail: check it.
  BehaviorTree naive = t;
  auto& root_kids = naive.node(naive.root).children;
  std::swap(root_kids[1], root_kids[2]);
  CHECK(planner.simulate(naive, m, m.starts[0]) == Status::Failure);
}

TEST_CASE("an unresolvable conflict and an unreachable condition are reported", "[backchaining]") {
  PlannerParams strict;
  strict.gaps = false;  // an unreachable condition is an error, not a gap
  Backchainer planner(strict);
  CHECK_THROWS_AS(planner.build(conflict_model(true)), PlanningError);
  CHECK_THROWS_WITH(planner.build(conflict_model(true)), Catch::Contains("conflict"));

  TaskModel m = conflict_model(false);
  m.features.push_back("C");
  m.goal.push_back({2, Range{5, 6}});
  m.starts[0].push_back({2, Range{0, 0}});
  CHECK_THROWS_WITH(planner.build(m),
                    Catch::Contains("no action achieves 'C'") && Catch::Contains("the goal"));

  m = conflict_model(false);
  m.goal.clear();
  CHECK_THROWS_AS(planner.build(m), PlanningError);

  // An action that needs what only it achieves: the message says why the
  // achiever of the range does not count.
  TaskModel self;
  self.features = {"A"};
  const Range one{0.9, 1.1}, zero{-0.1, 0.1};
  self.actions = {ActionModel{"set_a", {{0, one}}, {{0, one}}}};
  self.starts = {{{0, zero}}};
  self.goal = {{0, one}};
  self.sequences = {{"set_a"}};
  CHECK_THROWS_WITH(
      planner.build(self),
      Catch::Contains("no action achieves 'A'") &&
          Catch::Contains("set_a -> [0.9, 1.1] (its subtree encloses this condition)"));
}

TEST_CASE("a step no demonstration shows stays in the tree as a gap the run asks about",
          "[backchaining]") {
  // B needs C in [5, 6], which no action achieves (a person who started
  // with it done): by default the tree keeps the check and the
  // self-simulation takes it as met, so the rest is still planned.
  TaskModel m = conflict_model(false);
  m.features.push_back("C");
  m.actions[1].pre.push_back({2, Range{5, 6}});
  m.starts[0].push_back({2, Range{0, 0}});
  Backchainer planner;
  const BehaviorTree tree = planner.build(m);
  REQUIRE(planner.stats().gaps.size() == 1);
  CHECK_THAT(planner.stats().gaps[0], Catch::Contains("no action achieves 'C' in [5, 6]"));
  bool checks_c = false;
  for (const auto& n : tree.nodes)
    checks_c = checks_c || (n.kind == NodeKind::RangeCondition && n.feature == "C");
  CHECK(checks_c);
  // Every action is planned: the gap did not cut the chain.
  for (std::size_t a = 0; a < m.actions.size(); ++a) {
    bool found = false;
    for (const auto& n : tree.nodes)
      found = found || (n.kind == NodeKind::Action && n.action == static_cast<int>(a));
    CHECK(found);
  }
  // Ticked where C is not met, the tree fails at that check (and a run
  // asks); where a person left it met, it runs to the goal.
  ModelWorld unmet(m, {0.0, 0.0, 0.0});
  CHECK(run(tree, unmet) != Status::Success);
  ModelWorld met(m, {0.0, 0.0, 5.5});
  CHECK(run(tree, met) == Status::Success);
  PlannerParams strict;
  strict.gaps = false;
  CHECK_THROWS_WITH(Backchainer(strict).build(m), Catch::Contains("no action achieves 'C'"));
}

TEST_CASE("a conflict whose breaker sits two levels deep moves up two levels, then left",
          "[backchaining]") {
  // Binary features. Goal: gx and gw. x sets gx; w (needs gx and wp) sets gw;
  // v (needs vp) sets wp; y sets vp but knocks gx back to 0. Backchaining
  // nests y in v's achievers inside w's: root [x, w[v[y]]], and y undoes gx
  // after x achieved it, right before w's guard checks it. Neither w nor v
  // can move (they hold the guard that fails), so y's subtree moves up out
  // of v's achievers, up out of w's, then left of x: [y, x, w[v]].
  TaskModel m;
  m.features = {"gx", "gw", "wp", "vp"};
  const Range one{0.9, 1.1}, zero{-0.1, 0.1};
  m.actions = {ActionModel{"x", {}, {{0, one}}}, ActionModel{"w", {{0, one}, {2, one}}, {{1, one}}},
               ActionModel{"v", {{3, one}}, {{2, one}}},
               ActionModel{"y", {}, {{3, one}, {0, zero}}}};
  m.starts = {{{0, zero}, {1, zero}, {2, zero}, {3, zero}}};
  m.goal = {{0, one}, {1, one}};
  m.sequences = {{"x", "y", "v", "w"}};
  Backchainer planner;
  const BehaviorTree t = planner.build(m);
  for (const char* a : {"x", "w", "v", "y"}) CHECK(count_actions(t, a) == 1);
  CHECK(achievers_before(t, "") == std::vector<std::string>{"y", "x", "w"});
  CHECK(achievers_before(t, "w") == std::vector<std::string>{"v"});
  CHECK(achievers_before(t, "v").empty());
  // Two moves up (out of v's achievers, out of w's) and one left of x.
  CHECK(planner.stats().conflicts_resolved == 3);
  CHECK(planner.simulate(t, m, m.starts[0]) == Status::Success);
  ModelWorld world(m, {0.0, 0.0, 0.0, 0.0});
  CHECK(run(t, world) == Status::Success);
  CHECK(world.started == std::vector<std::string>{"y", "x", "v", "w"});
}

TEST_CASE("grow adds subtrees at a failed pre-condition and leaves the rest untouched",
          "[backchaining]") {
  // Features: lid (0: lid on the can, 1: aside), in (trash in can). The
  // initial model only knows dispose (pre lid aside); the new demonstrations
  // show remove_lid starting with the lid on the can (paper §3.3.3, Fig. 11).
  TaskModel m;
  m.features = {"lid", "in"};
  const Range on{-0.1, 0.1}, aside{0.9, 1.1};
  m.actions = {ActionModel{"dispose", {{0, aside}, {1, on}}, {{1, aside}}}};
  m.starts = {{{0, aside}, {1, on}}};
  m.goal = {{1, aside}};
  m.sequences = {{"dispose"}};
  Backchainer planner;
  BehaviorTree t = planner.build(m);
  const BehaviorTree before = t;
  NodeId lid_pre = -1;
  auto ctx = classify_conditions(t);
  for (NodeId id : t.preorder())
    if (ctx[static_cast<std::size_t>(id)].role == ConditionRole::Pre &&
        t.node(id).condition.feature == 0)
      lid_pre = id;
  REQUIRE(lid_pre >= 0);
  // The lid is on the can: the tree cannot proceed.
  CHECK(planner.simulate(t, m, {{0, on}, {1, on}}) == Status::Failure);

  TaskModel merged = m;
  merged.actions.push_back(ActionModel{"remove_lid", {{0, on}, {1, on}}, {{0, aside}}});
  merged.starts = {{{0, on}, {1, on}}};
  merged.sequences = {{"remove_lid", "dispose"}};
  planner.grow(t, lid_pre, merged);
  CHECK(count_actions(t, "remove_lid") == 1);
  CHECK(achievers_before(t, "dispose") == std::vector<std::string>{"remove_lid"});
  CHECK(planner.simulate(t, merged, {{0, on}, {1, on}}) == Status::Success);
  CHECK(planner.simulate(t, merged, m.starts[0]) == Status::Success);
  // Old nodes keep their ids and content, except the one parent that now
  // holds the achievers sequence.
  int changed = 0;
  for (NodeId id = 0; id < before.size(); ++id) changed += t.node(id) == before.node(id) ? 0 : 1;
  CHECK(changed == 1);
  CHECK(t.node(lid_pre) == before.node(lid_pre));

  CHECK_THROWS_AS(planner.grow(t, t.root, merged), LogicError);
}

TEST_CASE("extension: the cluster criterion lets trees be built where eq. 6 misses a change",
          "[backchaining][extension]") {
  // Paper §4.3.2: dis_fingers missed for grasp_trash -> no tree. Measured on
  // a cohort of 20 participants with fast finger closures.
  // Without dis_fingers in F_post(grasp_trash), the adjacency step lets
  // move_to_trashcan start with an open hand and the tree lacks grasp_trash:
  // the paper's "BT only consisting of Move-to-Trash, Move-to-Target and
  // Release-Trash". A correct tree contains all four actions.
  int paper_built = 0, extension_built = 0;
  for (int p = 0; p < 20; ++p) {
    testing::TrashDemoStyle style;
    style.grasp_frames = 40;
    style.close_frames = 2 + p % 10;
    const auto demos = testing::make_trash_demos(3, 1000 + 10 * p, style);
    try {
      const BehaviorTree t =
          Backchainer().build(conditions::ConditionLearning(testing::paper_params()).learn(demos));
      paper_built += count_actions(t, "grasp_trash") == 1 ? 1 : 0;
    } catch (const PlanningError&) {
    }
    conditions::LearnerParams ext = testing::paper_params();
    ext.relevance = conditions::Relevance::PaperOrConsistent;
    const TaskModel m = conditions::ConditionLearning(ext).learn(demos);
    const BehaviorTree t = Backchainer().build(m);
    bool ok = true;
    for (const auto& s : m.starts) {
      ModelWorld world(m, middle_of(s, static_cast<int>(m.features.size())));
      ok = ok && run(t, world) == Status::Success;
    }
    extension_built += ok && count_actions(t, "grasp_trash") == 1 ? 1 : 0;
  }
  INFO("trees built: paper " << paper_built << "/20, extension " << extension_built << "/20");
  CHECK(paper_built < 20);
  CHECK(paper_built >= 10);
  CHECK(extension_built == 20);
}

namespace {
// Two objects, each reached, grabbed (a 4-5 cm, b 5.5-6.5 cm between the
// fingers), put at its place and dropped, shown in both orders (an
// order-free task). The goal: both placed, the hand open.
TaskModel two_objects_model() {
  TaskModel m;
  m.features = {"fingers", "hand_a", "hand_b", "a_at", "b_at"};
  const Range open{0.13, 0.15}, near{0.09, 0.11}, far{0.2, 0.3}, placed{0.0, 0.01};
  const Range closed[2] = {{0.04, 0.05}, {0.055, 0.065}};
  for (const char* kind : {"reach", "grab", "put", "drop"})
    for (int o = 0; o < 2; ++o) {
      const int hand = 1 + o, at = 3 + o;
      const Range& c = closed[o];
      ActionModel a;
      a.name = std::string(kind) + (o == 0 ? "_a" : "_b");
      if (a.name.rfind("reach", 0) == 0) {
        a.pre = {{0, open}};
        a.post = {{hand, near}};
      } else if (a.name.rfind("grab", 0) == 0) {
        a.pre = {{0, Range{c.lo, open.hi}}, {hand, near}};
        a.post = {{0, c}};
      } else if (a.name.rfind("put", 0) == 0) {
        a.pre = {{0, c}, {hand, near}};
        a.post = {{at, placed}};
      } else {
        a.pre = {{0, Range{c.lo, open.hi}}, {hand, Range{near.lo, 0.5}}, {at, placed}};
        a.post = {{0, open}, {hand, far}};
      }
      m.actions.push_back(a);
    }
  m.starts = {{{0, open}, {1, {0.3, 0.4}}, {2, {0.3, 0.4}}, {3, {0.4, 0.6}}, {4, {0.4, 0.6}}}};
  m.goal = {{3, placed}, {4, placed}, {0, open}};
  m.sequences = {{"reach_a", "grab_a", "put_a", "drop_a", "reach_b", "grab_b", "put_b", "drop_b"},
                 {"reach_b", "grab_b", "put_b", "drop_b", "reach_a", "grab_a", "put_a", "drop_a"}};
  return m;
}
}  // namespace

TEST_CASE("an order-free task: each achiever is the demonstrations' next writer of its feature",
          "[backchaining][order_free]") {
  // The goal's open hand: both drops open it, and each ends a demonstration.
  // The one to plan is the drop of the object the simulation grabbed last.
  const TaskModel m = two_objects_model();
  Backchainer planner;
  const BehaviorTree t = planner.build(m);
  CHECK(achievers_before(t, "") == std::vector<std::string>{"put_a", "put_b", "drop_b"});
  CHECK(achievers_before(t, "grab_b") == std::vector<std::string>{"drop_a", "reach_b"});
  ModelWorld world(m, middle_of(m.starts[0], 5));
  CHECK(run(t, world) == Status::Success);
  CHECK(world.started == m.sequences.front());
}

TEST_CASE("an achiever's post side holds what the action keeps that its guard needs",
          "[backchaining][order_free]") {
  // grab_b's post-condition is the fingers on b's width only; put_b's guard
  // also needs the hand at b, which grab_b keeps from its own guard. Without
  // it, the fingers opening from a's width would pass b's and count as b
  // grabbed while a is being dropped.
  const TaskModel m = two_objects_model();
  const BehaviorTree t = Backchainer().build(m);
  bool found = false;
  for (NodeId id : t.preorder()) {
    const BtNode& n = t.node(id);
    if (n.kind != NodeKind::ReactiveFallback || n.name != "grab_b") continue;
    found = true;
    std::vector<int> post;
    const BtNode& left = t.node(n.children.front());
    for (NodeId k : left.kind == NodeKind::RangeCondition ? std::vector<NodeId>{n.children.front()}
                                                          : left.children)
      post.push_back(t.node(k).condition.feature);
    std::sort(post.begin(), post.end());
    CHECK(post == std::vector<int>{0, 2});
  }
  CHECK(found);
}

TEST_CASE("achievers run in the demonstrations' order, not in the order their conditions failed",
          "[backchaining][order_free]") {
  // put's guard checks the fingers (feature 0) before the hand (feature 1),
  // and a person's grasp is not conditioned on the hand at the object (the
  // humanlike learner leaves it out when the hand's stops vary): the grasp is
  // planned first, the reach second, but every demonstration reaches first.
  TaskModel m;
  m.features = {"fingers", "hand", "at"};
  const Range open{0.9, 1.0}, closed{0.0, 0.1}, near{0.0, 0.1}, far{0.5, 1.0}, placed{0.9, 1.0};
  m.actions = {ActionModel{"grasp", {{0, open}}, {{0, closed}}},
               ActionModel{"reach", {{0, Range{0.0, 1.0}}}, {{1, near}}},
               ActionModel{"put", {{0, closed}, {1, near}}, {{2, placed}}}};
  m.starts = {{{0, open}, {1, far}, {2, Range{0.0, 0.1}}}};
  m.goal = {{2, placed}};
  m.sequences = {{"reach", "grasp", "put"}};
  const BehaviorTree t = Backchainer().build(m);
  CHECK(achievers_before(t, "put") == std::vector<std::string>{"reach", "grasp"});
  ModelWorld world(m, middle_of(m.starts[0], 3));
  CHECK(run(t, world) == Status::Success);
  CHECK(world.started == m.sequences.front());
}

TEST_CASE("an achiever conditioned on what its action is about comes before another object's",
          "[backchaining][order_free]") {
  // Both grasps close the hand; nothing the demonstrations showed singles
  // one out (neither is shown before put_b). The one for put_b is the one
  // conditioned on the hand at b, as put_b is.
  TaskModel m;
  m.features = {"fingers", "hand_a", "hand_b", "b_at"};
  const Range open{0.9, 1.0}, closed{0.0, 0.1}, near{0.0, 0.1}, far{0.5, 1.0}, placed{0.9, 1.0};
  m.actions = {ActionModel{"grasp_a", {{0, open}, {1, near}}, {{0, closed}}},
               ActionModel{"grasp_b", {{0, open}, {2, near}}, {{0, closed}}},
               ActionModel{"put_b", {{0, closed}, {2, near}}, {{3, placed}}}};
  m.starts = {{{0, open}, {1, far}, {2, near}, {3, Range{0.0, 0.1}}}};
  m.goal = {{3, placed}};
  m.sequences = {{"put_b"}};
  const BehaviorTree t = Backchainer().build(m);
  CHECK(achievers_before(t, "put_b") == std::vector<std::string>{"grasp_b"});
  CHECK(count_actions(t, "grasp_a") == 0);
}

TEST_CASE("an achiever that needs what its action brings about is not ranked as being about it",
          "[backchaining][order_free]") {
  // Both releases open the hand for move_to_c. release_c shares the hand's
  // distance to C with move_to_c, but it needs the hand at C, which is what
  // move_to_c brings about: it comes after move_to_c, never for it.
  TaskModel m;
  m.features = {"fingers", "hand_b", "hand_c"};
  const Range open{0.9, 1.0}, closed{0.0, 0.1}, near{0.0, 0.1}, far{0.5, 1.0};
  m.actions = {ActionModel{"release_b", {{0, closed}, {1, near}}, {{0, open}}},
               ActionModel{"release_c", {{0, closed}, {2, near}}, {{0, open}}},
               ActionModel{"move_to_c", {{0, open}, {2, far}}, {{2, near}}}};
  m.starts = {{{0, closed}, {1, near}, {2, far}}};
  m.goal = {{2, near}};
  m.sequences = {{"move_to_c"}};
  const BehaviorTree t = Backchainer().build(m);
  CHECK(achievers_before(t, "move_to_c") == std::vector<std::string>{"release_b"});
  ModelWorld world(m, middle_of(m.starts[0], 3));
  CHECK(run(t, world) == Status::Success);
}

TEST_CASE("a goal condition met only inside an achiever that may be skipped gets its own branch",
          "[backchaining][robust]") {
  // The can's place needs an open hand; the demonstrations' start values of
  // the fingers straddle its range, so the pessimistic plan opens the hand
  // first, by the drop that needs the block placed: the block is handled
  // only inside the can's achievers. A robot that starts with its gripper
  // open skips them, and nothing would place the block.
  TaskModel m;
  m.features = {"fingers", "block_xy", "can_xy"};
  const Range table{0.3, 0.4}, placed{0.0, 0.05};
  m.actions = {ActionModel{"place_block", {{1, table}}, {{1, placed}, {0, Range{0.03, 0.05}}}},
               ActionModel{"open_hand", {{1, placed}}, {{0, Range{0.12, 0.14}}}},
               ActionModel{"place_can", {{0, Range{0.116, 0.146}}}, {{2, placed}}}};
  m.starts = {{{0, Range{0.11, 0.14}}, {1, table}, {2, table}}};
  m.goal = {{2, placed}, {1, placed}};
  m.sequences = {{"place_block", "open_hand", "place_can"}};
  const BehaviorTree t = Backchainer().build(m);
  const auto root = achievers_before(t, "");
  CHECK(std::find(root.begin(), root.end(), "place_block") != root.end());
  CHECK(count_actions(t, "place_block") == 1);  // the nested one is never entered: pruned
  for (const double fingers : {0.11, 0.14}) {   // closed a little, and open
    ModelWorld world(m, {fingers, 0.35, 0.35});
    CHECK(run(t, world) == Status::Success);
    CHECK(world.features[1] <= 0.05);
  }
}

TEST_CASE("an achiever the demonstrations show before its action is ranked by what it is about",
          "[backchaining][order_free]") {
  // The drop of b needs the hand closed (the gripper starts wider open than
  // the drop leaves a hand); both grasps close it and both are shown before
  // the drop. The grasp of b needs b on a surface, which the drop also
  // brings about, but the demonstrations show that grasp before the drop:
  // it is about b, as the drop is, and comes first.
  TaskModel m;
  m.features = {"fingers", "b_z", "b_xy"};
  const Range open{0.9, 1.0}, closed{0.0, 0.1}, surface{0.0, 0.02}, above{0.1, 0.2},
      spot{0.0, 0.01}, released{0.8, 0.85};
  m.actions = {
      ActionModel{"grasp_a", {{0, open}}, {{0, closed}}},
      ActionModel{"drop_a", {{0, closed}}, {{0, open}}},
      ActionModel{"grasp_b", {{0, open}, {1, surface}}, {{0, closed}}},
      ActionModel{"lift_b", {{0, closed}}, {{1, above}}},
      ActionModel{"drop_b", {{0, closed}, {1, above}}, {{0, released}, {1, surface}, {2, spot}}}};
  m.starts = {{{0, open}, {1, surface}, {2, Range{0.4, 0.5}}}};
  m.goal = {{2, spot}};
  m.sequences = {{"grasp_a", "drop_a", "grasp_b", "lift_b", "drop_b"}};
  const BehaviorTree t = Backchainer().build(m);
  CHECK(achievers_before(t, "drop_b") == std::vector<std::string>{"grasp_b"});
  CHECK(count_actions(t, "grasp_a") == 0);
}

TEST_CASE("the goal's last achiever is done only where the goal needs what it keeps",
          "[backchaining][order_free]") {
  // The drop keeps the ball where it was put (its pre-condition, wider than
  // the goal's). Its done side checks the ball at the goal's spot too: the
  // open hand at a drop's distance from the ball alone is also met by a
  // hand on its way to the ball, and the ball would never be placed.
  TaskModel m;
  m.features = {"fingers", "hand", "xy"};
  const Range open{0.12, 0.14}, closed{0.03, 0.05}, near{0.0, 0.1}, away{0.15, 0.3};
  m.actions = {ActionModel{"reach", {{0, open}}, {{1, near}}},
               ActionModel{"grasp", {{0, open}, {1, near}}, {{0, closed}}},
               ActionModel{"place", {{0, closed}, {1, near}}, {{2, Range{0.0, 0.01}}}},
               ActionModel{"drop", {{0, closed}, {2, Range{0.0, 0.08}}}, {{0, open}, {1, away}}}};
  m.starts = {{{0, open}, {1, Range{0.4, 0.5}}, {2, Range{0.5, 0.6}}}};
  // The goal's spot as wide as most of the drop's range, or far narrower
  // (people who place exactly, a drop learned from wider placements).
  const double spot = GENERATE(0.07, 0.02);
  INFO("goal xy in [0, " << spot << "]");
  m.goal = {{2, Range{0.0, spot}}, {0, open}, {1, away}};
  m.sequences = {{"reach", "grasp", "place", "drop"}};
  const BehaviorTree t = Backchainer().build(m);
  bool found = false;
  for (NodeId id : t.preorder()) {
    const BtNode& n = t.node(id);
    if (n.kind != NodeKind::ReactiveFallback || n.name != "drop") continue;
    found = true;
    const BtNode& left = t.node(n.children.front());
    std::vector<int> post;
    for (NodeId k : left.kind == NodeKind::RangeCondition ? std::vector<NodeId>{n.children.front()}
                                                          : left.children)
      post.push_back(t.node(k).condition.feature);
    std::sort(post.begin(), post.end());
    CHECK(post == std::vector<int>{0, 1, 2});
  }
  CHECK(found);
  ModelWorld world(m, {0.13, 0.45, 0.55});
  CHECK(run(t, world) == Status::Success);
}
