// BehaviorTree.CPP 4 XML export / import, DOT and SVG.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <sstream>

#include "backchaining/backchaining.hpp"
#include "ilbert/bt_export.hpp"
#include "ilbert/error.hpp"
#include "ilbert_conditions/condition_learning.hpp"
#include "support/svg_check.hpp"
#include "support/trash_features.hpp"

using namespace ilbert;

namespace {

struct Learned {
  TaskModel model;
  BehaviorTree tree;
  std::vector<std::string> actions;
};

Learned learned_trash() {
  Learned l;
  l.model = conditions::ConditionLearning(testing::paper_params())
                .learn(testing::make_trash_demos(3, 100));
  l.tree = backchain::Backchainer().build(l.model);
  for (const auto& a : l.model.actions) l.actions.push_back(a.name);
  return l;
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

int line_of(const std::string& text, const std::string& what) {
  const std::size_t at = text.find(what);
  return at == std::string::npos
             ? -1
             : 1 + static_cast<int>(
                       std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

}  // namespace

TEST_CASE("format_double writes the shortest text that reads back exactly", "[bt_xml]") {
  for (double v : {0.0, 0.1, -0.0455, 1.0 / 3, 1e-300, 123456.789, std::nextafter(0.9, 0.0)})
    CHECK(std::strtod(format_double(v).c_str(), nullptr) == v);
  CHECK(format_double(0.1) == "0.1");
  CHECK(format_double(INFINITY) == "inf");
  CHECK(format_double(-INFINITY) == "-inf");
}

TEST_CASE("the learned tree exports as BT.CPP 4 XML with a TreeNodesModel", "[bt_xml]") {
  const Learned l = learned_trash();
  const std::string xml = to_btcpp_xml(l.tree, l.model.features, l.actions);
  CHECK(xml.find("<root BTCPP_format=\"4\" main_tree_to_execute=\"MainTree\">") !=
        std::string::npos);
  CHECK(count(xml, "<BehaviorTree ID=\"MainTree\">") == 1);
  CHECK(count(xml, "<TreeNodesModel>") == 1);
  CHECK(xml.find("<Condition ID=\"RangeCondition\">") != std::string::npos);
  CHECK(xml.find("<input_port name=\"feature\" type=\"std::string\">") != std::string::npos);
  CHECK(xml.find("<input_port name=\"lo\" type=\"double\">") != std::string::npos);
  for (const auto& a : l.actions) {
    CHECK(count(xml, "<Action ID=\"" + a + "\"/>") == 1);
    CHECK(count(xml, "<" + a + "/>") == 1);  // compact form in the tree
  }
  CHECK(xml.find("<Action ID=\"RequestFeatures\"/>") != std::string::npos);
  CHECK(xml.find("<RangeCondition feature=\"dis_fingers\" lo=") != std::string::npos);
  CHECK(xml.find("<Condition ID=\"RangeCondition\" ") == std::string::npos);  // never explicit
  // One element per line.
  std::istringstream lines(xml);
  for (std::string line; std::getline(lines, line);) CHECK(count(line, "<") <= 2);
  CHECK(count(xml, "<RangeCondition ") + count(xml, "<ReactiveSequence") > 20);
}

TEST_CASE("export -> import -> export is identical and the imported tree is the same", "[bt_xml]") {
  const Learned l = learned_trash();
  const std::string xml = to_btcpp_xml(l.tree, l.model.features, l.actions);
  BehaviorTree back = from_btcpp_xml(xml, "bt.xml");
  // Actions get their indices from the TreeNodesModel order; features by name.
  bind_names(back, l.model.features, l.actions, "bt.xml");
  CHECK(back.same_shape(l.tree.compacted()));
  CHECK(to_btcpp_xml(back, l.model.features, l.actions) == xml);
  // And without binding, the names alone reproduce the text.
  CHECK(to_btcpp_xml(from_btcpp_xml(xml, "bt.xml"), {}, l.actions) == xml);
  // The imported tree runs: self-simulation still succeeds from every S(d).
  backchain::Backchainer planner;
  for (const auto& s : l.model.starts) CHECK(planner.simulate(back, l.model, s) == Status::Success);
}

TEST_CASE("import reads the explicit forms and hand-written files", "[bt_xml]") {
  const std::string xml = R"(<?xml version="1.0"?>
<!-- a comment -->
<root BTCPP_format="4">
  <BehaviorTree ID="T">
    <ReactiveFallback name="a &amp; b">
      <Condition ID="RangeCondition" feature="x" lo="-inf" hi='2.5'/>
      <Inverter>
        <Action ID="push"/>
      </Inverter>
    </ReactiveFallback>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="push"/>
  </TreeNodesModel>
</root>
)";
  BehaviorTree t = from_btcpp_xml(xml, "h.xml");
  REQUIRE(t.size() == 4);
  CHECK(t.id == "T");
  CHECK(t.node(t.root).kind == NodeKind::ReactiveFallback);
  CHECK(t.node(t.root).name == "a & b");
  CHECK(t.node(1).condition.range == Range{-INFINITY, 2.5});
  CHECK(t.node(3).action == -1);  // bound by name, never by TreeNodesModel's order
  CHECK(t.node(3).action_name == "push");
  CHECK_THROWS_WITH(bind_names(t, {"y"}, {"push"}, "h.xml"), Catch::Contains("'x'"));
  bind_names(t, {"x"}, {"pull", "push"}, "h.xml");
  CHECK(t.node(3).action == 1);
}

TEST_CASE("import errors name the file, line and reason", "[bt_xml]") {
  auto error_of = [](const std::string& xml) -> InputError {
    try {
      from_btcpp_xml(xml, "bad.xml");
    } catch (const InputError& e) {
      return e;
    }
    FAIL("no error");
    return InputError("");
  };
  const std::string head =
      "<root BTCPP_format=\"4\" main_tree_to_execute=\"M\">\n<BehaviorTree ID=\"M\">\n";
  const std::string tail = "</BehaviorTree>\n</root>\n";
  InputError e = error_of(head + "<Sequence>\n<Jump/>\n</Sequence>\n" + tail);
  CHECK(e.where().file == "bad.xml");
  CHECK(e.where().line == 4);
  CHECK_THAT(e.message(), Catch::Contains("unknown node type 'Jump'"));
  e = error_of(head + "<RangeCondition feature=\"x\" lo=\"0\" hi=\"1\" value=\"2\"/>\n" + tail);
  CHECK(e.where().line == 3);
  CHECK_THAT(e.message(), Catch::Contains("no port 'value'"));
  e = error_of(head + "<RangeCondition feature=\"x\" lo=\"zero\" hi=\"1\"/>\n" + tail);
  CHECK_THAT(e.message(), Catch::Contains("not a number"));
  e = error_of(head + "<Sequence>\n<RequestFeatures/>\n" + tail);
  CHECK_THAT(e.message(), Catch::Contains("does not match"));
  e = error_of("<root BTCPP_format=\"3\"/>");
  CHECK_THAT(e.message(), Catch::Contains("BTCPP_format"));
  e = error_of(
      "<root main_tree_to_execute=\"X\"><BehaviorTree "
      "ID=\"M\"><RequestFeatures/></BehaviorTree></root>");
  CHECK_THAT(e.message(), Catch::Contains("'X'"));
  e = error_of(head + "<Sequence>\n");
  CHECK_THAT(e.message(), Catch::Contains("not closed"));
  e = error_of(head + "<Inverter>\n<RequestFeatures/>\n<RequestFeatures/>\n</Inverter>\n" + tail);
  CHECK_THAT(e.message(), Catch::Contains("exactly one child"));
}

TEST_CASE("export refuses action names that are not BT.CPP node IDs", "[bt_xml]") {
  BehaviorTree t;
  t.root = t.add_action(0, "move to trash");
  CHECK_THROWS_AS(to_btcpp_xml(t, {}, {"move to trash"}), LogicError);
  CHECK_THROWS_AS(to_btcpp_xml(t, {}, {"Sequence"}), LogicError);
}

TEST_CASE("DOT and SVG drawings contain every node and edge", "[bt_xml]") {
  const Learned l = learned_trash();
  const BehaviorTree t = l.tree.compacted();
  const std::string dot = to_dot(t, l.model.features, l.actions);
  CHECK(dot.rfind("digraph MainTree {", 0) == 0);
  CHECK(count(dot, " -> n") == t.size() - 1);
  CHECK(count(dot, "shape=ellipse") ==
        count(to_btcpp_xml(t, l.model.features, l.actions), "<RangeCondition "));
  CHECK(dot.find("dis_fingers in [") != std::string::npos);

  const std::string svg = to_svg(t, l.model.features, l.actions);
  CHECK(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0) == 0);
  CHECK(count(svg, "<polyline ") == t.size() - 1);
  CHECK(count(svg, "<ellipse ") + count(svg, "<rect ") == t.size());
  CHECK(count(svg, "<text ") == t.size());
  CHECK(svg.find("move_to_trashcan</text>") != std::string::npos);

  // Layout: a parent is centred over its children, siblings do not overlap.
  BehaviorTree small;
  NodeId a = small.add_action(0, "a");
  NodeId b = small.add_action(1, "b");
  small.root = small.add_control(NodeKind::Sequence, {a, b});
  const std::string s = to_svg(small, {}, {"a", "b"});
  auto text_x = [&](const std::string& label) {
    const std::size_t end = s.find(">" + label + "</text>");
    const std::size_t start = s.rfind("<text x=\"", end);
    return std::stod(s.substr(start + 9));
  };
  CHECK(text_x("-&gt;") == Approx(0.5 * (text_x("a") + text_x("b"))));
  CHECK(text_x("b") - text_x("a") >= 40);
}

TEST_CASE("the SVG drawing keeps a page's proportions and no label overlaps", "[bt_xml]") {
  // The learned trash tree (some 50 nodes; 20:1 as a plain tidy tree).
  const Learned l = learned_trash();
  const BehaviorTree t = l.tree.compacted();
  REQUIRE(t.size() > 40);
  const test::TreeDrawing d = test::measure_tree_svg(to_svg(t, l.model.features, l.actions));
  INFO(d.width << " x " << d.height << "; " << (d.problems.empty() ? "" : d.problems.front()));
  CHECK(d.boxes == static_cast<int>(t.size()));
  CHECK(d.edges == static_cast<int>(t.size()) - 1);
  CHECK(d.problems.empty());
  CHECK(d.aspect() >= 1.0 / 3);
  CHECK(d.aspect() <= 3.0);
  // Wider and deeper than any learned one: 30 fallbacks of long conditions
  // under one sequence, and a chain 12 deep.
  BehaviorTree wide;
  std::vector<NodeId> subtrees;
  for (int k = 0; k < 30; ++k) {
    std::vector<NodeId> kids;
    for (int c = 0; c < 3; ++c)
      kids.push_back(wide.add_condition(Condition{c, Range{-0.125, 0.0625 * k}}, ""));
    kids.push_back(wide.add_action(k % 4, ""));
    subtrees.push_back(wide.add_control(NodeKind::Fallback, kids));
  }
  NodeId chain = wide.add_control(NodeKind::Sequence, subtrees);
  for (int k = 0; k < 12; ++k) chain = wide.add_control(NodeKind::Sequence, {chain});
  wide.root = chain;
  const std::vector<std::string> features = {"distance_hand_trash", "distance_trash_trashcan",
                                             "fingers"};
  const test::TreeDrawing w =
      test::measure_tree_svg(to_svg(wide, features, {"move", "grasp", "carry", "release"}));
  INFO(w.width << " x " << w.height << "; " << (w.problems.empty() ? "" : w.problems.front()));
  CHECK(w.boxes == static_cast<int>(wide.size()));
  CHECK(w.problems.empty());
  CHECK(w.aspect() >= 1.0 / 3);
  CHECK(w.aspect() <= 3.0);
  // The check sees an overlap.
  const std::string two =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"200\" height=\"100\">"
      "<rect x=\"10\" y=\"10\" width=\"60\" height=\"28\"/><text x=\"40\" "
      "y=\"24\">a</text><rect x=\"50\" y=\"20\" width=\"60\" height=\"28\"/>"
      "<text x=\"80\" y=\"34\">b</text></svg>";
  CHECK(test::measure_tree_svg(two).problems.size() == 1);
}

TEST_CASE("import refuses NaN and inverted ranges and nesting beyond its bound", "[bt_xml]") {
  auto tree = [](const std::string& body) {
    return "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"T\">\n" + body +
           "\n</BehaviorTree>\n</root>\n";
  };
  for (const std::string range :
       {"lo=\"nan\" hi=\"1\"", "lo=\"0\" hi=\"nan\"", "lo=\"2\" hi=\"1\""})
    CHECK_THROWS_WITH(
        from_btcpp_xml(tree("<RangeCondition feature=\"x\" " + range + "/>"), "bt.xml"),
        Catch::Contains("bt.xml:3") && Catch::Contains("is not ordered (lo <= hi)"));
  std::string deep;
  for (int i = 0; i < 100000; ++i) deep += "<Sequence>";  // recursion here overflowed the stack
  CHECK_THROWS_WITH(from_btcpp_xml(tree(deep), "bt.xml"),
                    Catch::Contains("nested deeper than 256 levels"));
}

namespace {

// A world that is the feature vector: an action runs two updates, then sets
// its post-condition features to the middle of their ranges. Action
// `refresh` (when >= 0) stands for BT.CPP's RequestFeatures, a synchronous
// action: only it copies the world's features into what the tree reads.
class FeatureWorld : public ActionRunner {
 public:
  FeatureWorld(const TaskModel& m, int refresh) : model(m), refresh_action(refresh) {
    for (const auto& c : m.starts.front())
      features[static_cast<std::size_t>(c.feature)] = 0.5 * (c.range.lo + c.range.hi);
    seen = features;
  }
  const TaskModel& model;
  int refresh_action;
  std::vector<double> features = std::vector<double>(model.features.size(), 0.0);
  std::vector<double> seen;  // what the tree's conditions read
  std::vector<std::string> events;
  int refreshes = 0;
  std::map<int, int> progress;

  Status start(int a) override {
    if (a == refresh_action) {
      std::copy(features.begin(), features.end(), seen.begin());
      ++refreshes;
      return Status::Success;
    }
    events.push_back("start " + model.actions[static_cast<std::size_t>(a)].name);
    progress[a] = 0;
    return update(a);
  }
  Status update(int a) override {
    if (progress[a]++ < 2) return Status::Running;
    for (const auto& c : model.actions[static_cast<std::size_t>(a)].post)
      features[static_cast<std::size_t>(c.feature)] = 0.5 * (c.range.lo + c.range.hi);
    return Status::Success;
  }
  void halt(int a) override {
    events.push_back("halt " + model.actions[static_cast<std::size_t>(a)].name);
  }
};

// Ticks until SUCCESS (at most 300 ticks); the events with each tick's status.
// With `per_tick` the features are read before every tick (ilbert's runtime),
// else only when the refresh action runs (BT.CPP).
std::vector<std::string> trace(const BehaviorTree& tree, FeatureWorld& world, bool per_tick,
                               long* ticks = nullptr) {
  TreeExecutor ex(tree, static_cast<int>(world.features.size()));
  for (long i = 1; i <= 300; ++i) {
    if (per_tick) world.seen = world.features;
    const Status s = ex.tick(world.seen.data(), world);
    world.events.push_back(std::string("tick ") + status_name(s));
    if (ticks) *ticks = i;
    if (s == Status::Success) break;
  }
  return world.events;
}

}  // namespace

TEST_CASE("the exported tree ticks RequestFeatures on every root tick and runs as in ilbert",
          "[bt_xml]") {
  const Learned l = learned_trash();
  const std::string xml = to_btcpp_xml(l.tree, l.model.features, l.actions);
  // The structure BT.CPP instantiates: ReactiveSequence(RequestFeatures,
  // Sequence(achievers..., goal)), so only its last child can be RUNNING.
  BehaviorTree bt = from_btcpp_xml(xml, "bt.xml", true);
  bind_names(bt, l.model.features, l.actions, "bt.xml");
  const BtNode& root = bt.node(bt.root);
  REQUIRE(root.kind == NodeKind::ReactiveSequence);
  REQUIRE(root.children.size() == 2);
  CHECK(bt.node(root.children[0]).kind == NodeKind::RequestFeatures);
  const BtNode& inner = bt.node(root.children[1]);
  CHECK(inner.kind == NodeKind::Sequence);
  CHECK(inner.children.size() + 1 == l.tree.node(l.tree.root).children.size());
  CHECK(backchain::reactive_violations(bt).empty());

  // In BT.CPP RequestFeatures is a synchronous action that fills the
  // blackboard the conditions read: make it one here.
  const int refresh = static_cast<int>(l.actions.size());
  for (BtNode& n : bt.nodes)
    if (n.kind == NodeKind::RequestFeatures) {
      n.kind = NodeKind::Action;
      n.action = refresh;
      n.action_name = "RequestFeatures";
    }
  FeatureWorld in_ilbert(l.model, -1);
  const auto expected = trace(l.tree, in_ilbert, true);
  REQUIRE(expected.back() == "tick SUCCESS");
  FeatureWorld in_btcpp(l.model, refresh);
  long ticks = 0;
  CHECK(trace(bt, in_btcpp, false, &ticks) == expected);
  CHECK(in_btcpp.refreshes == ticks);  // every root tick refreshed the features

  // import(export(tree)) is the planner's tree again and ticks identically.
  BehaviorTree back = from_btcpp_xml(xml, "bt.xml");
  bind_names(back, l.model.features, l.actions, "bt.xml");
  CHECK(back.same_shape(l.tree.compacted()));
  FeatureWorld again(l.model, -1);
  CHECK(trace(back, again, true) == expected);
}

TEST_CASE("bt.xml written before the RequestFeatures wrapping still loads", "[bt_xml]") {
  // The old export: RequestFeatures first in a plain root Sequence.
  const std::string old = R"(<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence name="root">
      <RequestFeatures/>
      <ReactiveFallback name="push">
        <RangeCondition feature="x" lo="0.9" hi="1.1"/>
        <ReactiveSequence name="push_pre">
          <RangeCondition feature="x" lo="-1" hi="2"/>
          <push/>
        </ReactiveSequence>
      </ReactiveFallback>
      <ReactiveSequence name="goal">
        <RangeCondition feature="x" lo="0.9" hi="1.1"/>
      </ReactiveSequence>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="RequestFeatures"/>
    <Action ID="push"/>
  </TreeNodesModel>
</root>
)";
  const BehaviorTree t = from_btcpp_xml(old, "bt.xml");
  REQUIRE(t.node(t.root).kind == NodeKind::Sequence);
  CHECK(t.node(t.node(t.root).children[0]).kind == NodeKind::RequestFeatures);
  const std::string now = to_btcpp_xml(t, {}, {"push"});
  CHECK(now.find("<ReactiveSequence name=\"every_tick\">") != std::string::npos);
  CHECK(from_btcpp_xml(now, "bt.xml") == t);
}

TEST_CASE("what BT.CPP 4 writes back imports; what the runtime cannot tick is named", "[bt_xml]") {
  // As Tree::WriteTreeToXML(tree, true, true) writes it: metadata, default
  // instance names, the built-in models sorted in with the task's actions.
  const std::string written = R"(<root BTCPP_format="4">
    <BehaviorTree ID="MainTree" _fullpath="">
        <Sequence name="Sequence" _uid="1">
            <RangeCondition name="RangeCondition" _uid="2" feature="x" lo="0" hi="1"/>
            <push name="push" _uid="3" _description="Push it."/>
        </Sequence>
    </BehaviorTree>
    <TreeNodesModel>
        <Action ID="AlwaysFailure"/>
        <Condition ID="RangeCondition"/>
        <Decorator ID="RetryUntilSuccessful"/>
        <Action ID="push"/>
    </TreeNodesModel>
</root>
)";
  BehaviorTree t = from_btcpp_xml(written, "w.xml");
  bind_names(t, {"x"}, {"pull", "push"}, "w.xml");
  REQUIRE(t.size() == 3);
  CHECK(t.node(t.root).name.empty());  // name="Sequence" is BT.CPP's default
  CHECK(t.node(t.node(t.root).children[1]).action == 1);
  CHECK(t.node(t.node(t.root).children[1]).description == "Push it.");

  auto fails = [](const std::string& tree, const std::string& text) {
    const std::string xml =
        "<root BTCPP_format=\"4\"><BehaviorTree ID=\"T\">\n" + tree + "\n</BehaviorTree></root>";
    CHECK_THROWS_WITH(from_btcpp_xml(xml, "e.xml"),
                      Catch::Contains("e.xml:2:") && Catch::Contains(text));
  };
  fails("<RetryUntilSuccessful num_attempts=\"3\"><AlwaysSuccess/></RetryUntilSuccessful>",
        "<AlwaysSuccess> is a BehaviorTree.CPP node that ilbert's runtime does not execute");
  fails("<Sequence _skipIf=\"done\"><RequestFeatures/></Sequence>",
        "_skipIf is a BehaviorTree.CPP script");
  fails("<Sequence _frobnicate=\"1\"><RequestFeatures/></Sequence>",
        "unknown attribute _frobnicate");
}
