// A hand-edited tree in both runtimes (issue 19): every decorator ilbert's
// runtime gained, SequenceWithMemory and a file of SubTrees tick the same in
// BehaviorTree.CPP 4.10 and in ilbert on recorded feature sequences, and each
// survives export -> BT.CPP -> WriteTreeToXML (plain and with metadata) ->
// import as the same tree with the same behaviour.
#include <catch2/catch.hpp>
#include <fstream>
#include <map>
#include <sstream>

#include "btcpp_rig.hpp"
#include "ilbert/bt_export.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

/// The children at `slots` (parent, child index) each wrapped in a decorator
/// of `kind`.
BehaviorTree wrap_slots(BehaviorTree t, const std::vector<std::pair<NodeId, std::size_t>>& slots,
                        NodeKind kind, long param) {
  for (const auto& [parent, i] : slots) {
    BtNode d;
    d.kind = kind;
    d.param = param;
    d.children = {t.node(parent).children[i]};
    const NodeId wrapped = t.add(std::move(d));
    t.node(parent).children[i] = wrapped;
  }
  return t.compacted();
}

/// Every Action of the tree wrapped in a decorator of `kind`.
BehaviorTree wrap_actions(BehaviorTree t, NodeKind kind, long param) {
  std::vector<std::pair<NodeId, std::size_t>> slots;  // parent, child index
  for (NodeId id : t.preorder())
    for (std::size_t i = 0; i < t.node(id).children.size(); ++i)
      if (t.node(t.node(id).children[i]).kind == NodeKind::Action) slots.emplace_back(id, i);
  return wrap_slots(std::move(t), slots, kind, param);
}

/// Every guard (a sequence ending in an Action) wrapped in a decorator of
/// `kind`: its pre-conditions fail on the recorded features now and then.
BehaviorTree wrap_guards(BehaviorTree t, NodeKind kind, long param) {
  std::vector<std::pair<NodeId, std::size_t>> slots;
  for (NodeId id : t.preorder())
    for (std::size_t i = 0; i < t.node(id).children.size(); ++i) {
      const BtNode& c = t.node(t.node(id).children[i]);
      if (c.kind == NodeKind::ReactiveSequence && !c.children.empty() &&
          t.node(c.children.back()).kind == NodeKind::Action)
        slots.emplace_back(id, i);
    }
  return wrap_slots(std::move(t), slots, kind, param);
}

/// Every action's done side (the first child of its ReactiveFallback: the
/// post-condition check) wrapped in a decorator of `kind`: it fails on the
/// recorded features until the action has run.
BehaviorTree wrap_checks(BehaviorTree t, NodeKind kind, long param) {
  std::vector<std::pair<NodeId, std::size_t>> slots;
  for (NodeId id : t.preorder())
    if (t.node(id).kind == NodeKind::ReactiveFallback && t.node(id).children.size() > 1)
      slots.emplace_back(id, 0);
  return wrap_slots(std::move(t), slots, kind, param);
}

/// Every Sequence but the root turned into a SequenceWithMemory.
BehaviorTree with_memory(BehaviorTree t) {
  for (NodeId id : t.preorder())
    if (id != t.root && t.node(id).kind == NodeKind::Sequence)
      t.node(id).kind = NodeKind::SequenceWithMemory;
  return t;
}

struct Rig {
  std::unique_ptr<PluginRegistry> registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session{
      load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", registry.get()),
      *registry, quiet};
  test::TempDir dir{"btcpp-edited"};
  LearnedModel model = *test::learn_for_btcpp(session, dir.path());
  std::vector<std::vector<std::vector<double>>> sequences{
      test::recorded_features(session, model, "", 4),
      test::recorded_features(session, model, "reactivity_drop", 4)};
};

Rig& rig() {
  static Rig r;
  return r;
}

/// Same root status on every tick and the same starts and halts.
void check_same(const LearnedModel& m, const std::string& xml,
                const std::vector<std::vector<double>>& sequence, double tick_hz = 30.0) {
  const auto ours = test::tick_ilbert(m, sequence, tick_hz);
  const auto theirs = test::tick_btcpp(m, xml, sequence, tick_hz == 30.0 ? 0.0 : tick_hz);
  REQUIRE(ours.status.size() == theirs.status.size());
  for (std::size_t t = 0; t < ours.status.size(); ++t) {
    INFO("tick " << t + 1);
    REQUIRE(ours.status[t] == theirs.status[t]);
  }
  CHECK(ours.events == theirs.events);
}

/// export -> BT.CPP -> WriteTreeToXML -> import: the same tree, the same behaviour.
void check_round_trip(const LearnedModel& m, const std::string& xml,
                      const std::vector<std::vector<double>>& sequence) {
  for (const bool metadata : {false, true}) {
    INFO((metadata ? "with metadata" : "plain"));
    const LearnedModel back = test::with_tree(m, test::written_by_btcpp(m, xml, metadata));
    CHECK(test::tree_shape(back.tree, back.tree.root) == test::tree_shape(m.tree, m.tree.root));
    const auto a = test::tick_ilbert(m, sequence);
    const auto b = test::tick_ilbert(back, sequence);
    CHECK(a.status == b.status);
    CHECK(a.events == b.events);
  }
}

std::vector<std::string> names_of(const LearnedModel& m) {
  std::vector<std::string> out;
  for (const auto& a : m.model.actions) out.push_back(a.name);
  return out;
}

}  // namespace

TEST_CASE("every decorator and SequenceWithMemory tick the same in BT.CPP and in ilbert",
          "[btcpp][decorators]") {
  Rig& r = rig();
  const std::vector<std::pair<std::string, BehaviorTree>> edits{
      // On the guards it changes nothing where no guard fails (the trash
      // tree on the learner's defaults): on the checks it skips actions.
      {"ForceSuccess", wrap_guards(r.model.tree, NodeKind::ForceSuccess, 0)},
      {"ForceSuccess", wrap_checks(r.model.tree, NodeKind::ForceSuccess, 0)},
      {"ForceFailure", wrap_actions(r.model.tree, NodeKind::ForceFailure, 0)},
      {"Inverter", wrap_actions(r.model.tree, NodeKind::Inverter, 0)},
      {"RetryUntilSuccessful", wrap_guards(r.model.tree, NodeKind::RetryUntilSuccessful, 3)},
      {"RetryUntilSuccessful", wrap_guards(r.model.tree, NodeKind::RetryUntilSuccessful, -1)},
      {"Repeat", wrap_actions(r.model.tree, NodeKind::Repeat, 2)},
      {"SequenceWithMemory", with_memory(r.model.tree)}};
  std::vector<std::vector<std::string>> plain;
  for (const auto& sequence : r.sequences)
    plain.push_back(test::tick_ilbert(r.model, sequence).events);
  std::map<std::string, int> changed_by;
  for (const auto& [what, tree] : edits) {
    INFO(what);
    LearnedModel m = r.model;
    m.tree = tree;
    const std::string xml = to_btcpp_xml(m.tree, m.model.features, names_of(m));
    REQUIRE(xml.find("<" + what) != std::string::npos);
    int ran_through = 0;  // sequences the edited tree ticks to the end in both runtimes
    int changed = 0;      // sequences on which the node changes what happens
    for (std::size_t k = 0; k < r.sequences.size(); ++k) {
      check_same(m, xml, r.sequences[k]);
      const auto edited = test::tick_ilbert(m, r.sequences[k]);
      ran_through += !edited.rejected;
      changed += edited.events != plain[k];
    }
    CHECK(ran_through > 0);
    changed_by[what] += changed;
    check_round_trip(m, xml, r.sequences[1]);
  }
  // Each node changes what happens on a recorded sequence in one of its
  // places (the test would see it ticked wrongly there).
  for (const auto& [what, n] : changed_by) {
    INFO(what);
    CHECK(n > 0);
  }
}

TEST_CASE(
    "a Timeout halts the same action at the same tick in BT.CPP (a timer) and in ilbert "
    "(counted ticks)",
    "[btcpp][decorators]") {
  Rig& r = rig();
  LearnedModel m = r.model;
  // 10 Hz in real time for BT.CPP; 450 ms is 4.5 periods, so its timer fires
  // half a period away from any tick: ilbert's runtime halts at the 5th tick.
  m.tree = wrap_actions(r.model.tree, NodeKind::Timeout, 450);
  const std::string xml = to_btcpp_xml(m.tree, m.model.features, names_of(m));
  // Three seconds from tick 30 on, where grasp_trash (7 ticks) runs.
  REQUIRE(r.sequences[0].size() >= 60);
  const std::vector<std::vector<double>> first(r.sequences[0].begin() + 30,
                                               r.sequences[0].begin() + 60);
  check_same(m, xml, first, 10.0);
  const auto ours = test::tick_ilbert(m, first, 10.0);
  long halts = 0;
  for (const auto& e : ours.events) halts += e.find(" halt ") != std::string::npos;
  CHECK(halts > 0);  // the timeout fired
  check_round_trip(m, xml, first);
}

TEST_CASE("a file of SubTrees ticks in BT.CPP as ilbert inlines it, and comes back the same",
          "[btcpp][decorators]") {
  Rig& r = rig();
  for (const std::string fixture : {"subtree.xml", "decorated.xml"}) {
    INFO(fixture);
    std::ifstream in(test::source_dir() / "tests/data/edited_trees" / fixture);
    std::stringstream text;
    text << in.rdbuf();
    const LearnedModel m = test::with_tree(r.model, text.str());
    for (const auto& sequence : r.sequences) check_same(m, text.str(), sequence);
    // ilbert writes the inlined tree; it comes back the same.
    check_round_trip(m, to_btcpp_xml(m.tree, m.model.features, names_of(m)), r.sequences[1]);
    if (text.str().find("_autoremap") == std::string::npos) {
      check_round_trip(m, text.str(), r.sequences[1]);
      continue;
    }
    // BT.CPP 4.10's WriteTreeToXML drops _autoremap from a <SubTree>: what
    // it writes of this file, BT.CPP cannot load either, and ilbert names
    // the port that lost its value.
    const std::string written = test::written_by_btcpp(m, text.str(), false);
    CHECK(written.find("_autoremap") == std::string::npos);
    CHECK_THROWS(test::tick_btcpp(m, written, r.sequences[1]));
    CHECK_THROWS_WITH(from_btcpp_xml(written, "written.xml"),
                      Catch::Contains("reads blackboard entry 'xy_hi'"));
  }
}
