// Growing the tree from extra demonstrations (paper §3.3.3, Figure 6B) and
// what counts as a successful run: the tree's SUCCESS and the ground-truth
// check, both.
#include <catch2/catch.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "ilbert/bt_export.hpp"
#include "ilbert/refinement.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

const std::set<std::string> kLidActions{"move_to_lid", "grasp_lid", "move_to_drop_off",
                                        "release_lid"};

/// The subtree under `id` as text (kinds, names, features, actions), leaving
/// out the action subtrees of `skip` and collapsing a sequence that is left
/// with one child: the tree as it was before those subtrees were grown in.
std::string shape(const BehaviorTree& t, NodeId id, const std::set<std::string>& skip) {
  const BtNode& n = t.node(id);
  if (n.kind == NodeKind::Action) return "A:" + n.action_name;
  std::vector<std::string> kids;
  for (NodeId c : n.children) {
    const int a = subtree_action(t, c);
    if (a >= 0 && skip.count(t.node(c).name)) continue;
    kids.push_back(shape(t, c, skip));
  }
  if (n.kind == NodeKind::Sequence && kids.size() == 1 && n.name.empty()) return kids.front();
  std::string s = std::string(node_kind_name(n.kind)) + ":" + n.name;
  if (n.kind == NodeKind::RangeCondition) s += "(" + n.feature + ")";
  if (!kids.empty()) {
    s += "[";
    for (const auto& k : kids) s += k + ",";
    s += "]";
  }
  return s;
}

/// Action subtrees that contain a subtree of the same action (twice on one path).
std::vector<std::string> repeated_on_a_path(const BehaviorTree& t) {
  const auto parents = t.parents();
  std::vector<std::string> out;
  for (NodeId id : t.preorder()) {
    const int a = subtree_action(t, id);
    if (a < 0) continue;
    for (NodeId p = parents[static_cast<std::size_t>(id)]; p >= 0;
         p = parents[static_cast<std::size_t>(p)])
      if (subtree_action(t, p) == a) out.push_back(t.node(id).name);
  }
  return out;
}

/// The action names of every action subtree in the subtree under `id`.
std::multiset<std::string> actions_under(const BehaviorTree& t, NodeId id) {
  std::multiset<std::string> out;
  std::vector<NodeId> stack{id};
  while (!stack.empty()) {
    const BtNode& n = t.node(stack.back());
    stack.pop_back();
    if (n.kind == NodeKind::Action) out.insert(n.action_name);
    for (NodeId c : n.children) stack.push_back(c);
  }
  return out;
}

NodeId named(const BehaviorTree& t, const std::string& name) {
  for (NodeId id : t.preorder())
    if (t.node(id).name == name) return id;
  return -1;
}

}  // namespace

TEST_CASE("one dialogue with extra demonstrations grows every shown action in (Figure 6B)",
          "[refinement][growth]") {
  test::TrashSession t;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    INFO("seed " << seed);
    test::TempDir dir("growth");
    save_model(t.learn(dir / "recordings", seed), dir / "model");
    const LearnedModel before = load_model(dir / "model", t.session.pipeline());
    ModelStore store = ModelStore::open(dir / "model", t.session.pipeline());
    auto teacher = t.session.make_teacher("", "lid_on_can");
    Refiner refiner(t.session, store, *teacher);
    ExecuteOptions eo;
    eo.scenario = "lid_on_can";
    eo.seed = seed;
    const RefinementReport r = refiner.execute(eo);
    CHECK(r.execution.success);

    // One dialogue asked for demonstrations, and it grew the tree.
    std::vector<const RefinementRecord*> grown;
    for (const auto& rec : r.records)
      if (rec.failure == "unseen_state") grown.push_back(&rec);
    REQUIRE(grown.size() == 1);
    const RefinementRecord& g = *grown.front();
    REQUIRE(g.resolution == "grow");
    CHECK(g.action == "move_to_trash");
    CHECK(g.failed_feature == "dis_xy_trashcan_lid");
    std::set<std::string> added;
    for (const auto& a : g.added_actions) added.insert(a.name);
    CHECK(added == kLidActions);

    BehaviorTree after = from_btcpp_xml(g.tree_after_xml, "history.jsonl");
    std::vector<std::string> action_names;
    for (const auto& a : store.model().model.actions) action_names.push_back(a.name);
    bind_names(after, store.model().model.features, action_names, "history.jsonl");
    // Every shown action hangs in front of the failed guard, exactly once.
    const NodeId at = named(after, "move_to_trash");
    REQUIRE(at >= 0);
    const auto under = actions_under(after, at);
    for (const auto& a : kLidActions) CHECK(under.count(a) == 1);
    CHECK(repeated_on_a_path(after).empty());
    // The original subtrees are unchanged node for node: take the grown
    // subtrees out and the tree is the one learned (the ranges may differ:
    // Alg. 1's adjacency step fits them to the new neighbours).
    CHECK(shape(after, after.root, kLidActions) == shape(before.tree, before.tree.root, {}));
  }
}

namespace {

/// The simulated user, except that their extra demonstrations are folders the
/// learner cannot use (no recording in them).
class UnusableDemos : public Teacher {
 public:
  UnusableDemos(PluginPtr<Teacher> inner, fs::path dir) : inner_(std::move(inner)), dir_(dir) {}
  Answer ask(const Question& q, const TeacherContext& ctx) override {
    if (q.kind != Question::Kind::Demonstrate) return inner_->ask(q, ctx);
    fs::create_directories(dir_);
    Answer a;
    a.demos = {dir_};
    return a;
  }

 private:
  PluginPtr<Teacher> inner_;
  fs::path dir_;
};

}  // namespace

TEST_CASE("extra demonstrations the learner cannot use leave the failure unresolved, no crash",
          "[refinement][growth]") {
  test::TrashSession t;
  test::TempDir dir("growth-unusable");
  save_model(t.learn(dir / "recordings", 3), dir / "model");
  ModelStore store = ModelStore::open(dir / "model", t.session.pipeline());
  UnusableDemos teacher(t.session.make_teacher("", "lid_on_can"), dir / "empty_demo");
  Refiner refiner(t.session, store, teacher);
  ExecuteOptions eo;
  eo.scenario = "lid_on_can";
  eo.seed = 3;
  RefinementReport r;
  REQUIRE_NOTHROW(r = refiner.execute(eo));
  CHECK_FALSE(r.execution.success);
  bool told = false;
  for (const auto& [q, a] : r.unresolved)
    told = told || (q == "(the demonstrations could not be learned from)" &&
                    a.find("empty_demo") != std::string::npos);
  CHECK(told);
  for (const auto& rec : r.records) CHECK(rec.resolution != "grow");
}

TEST_CASE("a run succeeds only when the tree returned SUCCESS and the check holds",
          "[refinement][cli]") {
  test::TrashSession t;
  test::TempDir dir("honest");
  LearnedModel m = t.learn(dir / "recordings", 1);
  // A goal no state reaches: the actions run, the trash lands in the can (the
  // ground-truth check holds), and the tree still ends in FAILURE.
  for (auto& c : m.model.goal) c.range = Range{5.0, 6.0};
  const auto roles = classify_conditions(m.tree);
  for (NodeId id : m.tree.preorder())
    if (m.tree.node(id).kind == NodeKind::RangeCondition &&
        roles[static_cast<std::size_t>(id)].role == ConditionRole::Goal)
      m.tree.node(id).condition.range = Range{5.0, 6.0};
  ExecuteOptions eo;
  eo.seed = 1;
  const ExecutionReport r = t.session.execute(m, eo);
  CHECK(r.status == Status::Failure);
  CHECK(r.check);
  CHECK_FALSE(r.success);

  save_model(m, dir / "model");
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  const auto cli = test::run_cli("--json execute " + pipeline + " --model " +
                                 (dir / "model").string() + " --seed 1 --no-teacher");
  INFO(cli.err);
  CHECK(cli.exit_code == 1);
  const auto j = nlohmann::json::parse(cli.out);
  CHECK(j["ok"] == false);
  CHECK(j["execution"]["success"] == false);
  CHECK(j["execution"]["tree_status"] == "FAILURE");
  CHECK(j["execution"]["check"] == true);
  const auto text = test::run_cli("execute " + pipeline + " --model " + (dir / "model").string() +
                                  " --seed 1 --no-teacher");
  CHECK(text.exit_code == 1);
  CHECK(text.out.find("task NOT done (tree FAILURE, ground-truth check holds)") !=
        std::string::npos);
}
