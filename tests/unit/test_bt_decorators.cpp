// A hand-edited tree (issue 19): the decorators and SequenceWithMemory the
// runtime ticks as BehaviorTree.CPP 4.10 does (tests/btcpp checks them
// against the real library), their bt.xml ports, <SubTree> inlining with
// port remapping, and the errors for what the runtime cannot execute.
#include <catch2/catch.hpp>
#include <map>
#include <string>
#include <vector>

#include "ilbert/behavior_tree.hpp"
#include "ilbert/bt_export.hpp"
#include "ilbert/error.hpp"
#include "support/test_util.hpp"

using namespace ilbert;

namespace {

// Action a runs `duration[a]` updates, then returns `outcome[a]`.
class Runner : public ActionRunner {
 public:
  std::map<int, int> duration;
  std::map<int, Status> outcome;
  std::vector<std::string> log;
  Status start(int a) override {
    log.push_back("start " + std::to_string(a));
    left_[a] = duration[a];
    return step(a);
  }
  Status update(int a) override { return step(a); }
  void halt(int a) override { log.push_back("halt " + std::to_string(a)); }

 private:
  Status step(int a) {
    if (left_[a]-- > 0) return Status::Running;
    return outcome.count(a) ? outcome[a] : Status::Success;
  }
  std::map<int, int> left_;
};

BehaviorTree decorated(NodeKind kind, long param, int action = 0) {
  BehaviorTree t;
  BtNode d;
  d.kind = kind;
  d.param = param;
  d.children = {t.add_action(action, "a" + std::to_string(action))};
  t.root = t.add(d);
  return t;
}

std::vector<Status> ticks(TreeExecutor& ex, Runner& r, int n) {
  std::vector<Status> out;
  const double f[1] = {0.0};
  for (int i = 0; i < n; ++i) out.push_back(ex.tick(f, r));
  return out;
}

using S = Status;

std::string shape(const BehaviorTree& t, NodeId id) { return test::tree_shape(t, id, false); }

InputError import_error(const std::string& xml) {
  try {
    from_btcpp_xml(xml, "edited.xml");
  } catch (const InputError& e) {
    return e;
  }
  FAIL("no error for " << xml);
  return InputError("");
}

const std::string kModel =
    "<TreeNodesModel><Action ID=\"grasp\"/><Action ID=\"release\"/></TreeNodesModel>\n";

}  // namespace

TEST_CASE("ForceSuccess and ForceFailure pass Running and force the outcome", "[bt][decorators]") {
  Runner r;
  r.duration[0] = 1;
  r.outcome[0] = S::Failure;
  TreeExecutor yes(decorated(NodeKind::ForceSuccess, 0), 1);
  CHECK(ticks(yes, r, 2) == std::vector<S>{S::Running, S::Success});
  r.outcome[0] = S::Success;
  TreeExecutor no(decorated(NodeKind::ForceFailure, 0), 1);
  CHECK(ticks(no, r, 2) == std::vector<S>{S::Running, S::Failure});
}

TEST_CASE("RetryUntilSuccessful ticks a failed child again, as BT.CPP does", "[bt][decorators]") {
  Runner r;
  r.outcome[0] = S::Failure;
  SECTION("a child that fails at once: BT.CPP yields RUNNING between the attempts") {
    TreeExecutor ex(decorated(NodeKind::RetryUntilSuccessful, 3), 1);
    CHECK(ticks(ex, r, 4) == std::vector<S>{S::Running, S::Running, S::Failure, S::Running});
    CHECK(r.log == std::vector<std::string>{"start 0", "start 0", "start 0", "start 0"});
  }
  SECTION("a child that was running is started again within the same tick") {
    r.duration[0] = 1;
    TreeExecutor ex(decorated(NodeKind::RetryUntilSuccessful, 2), 1);
    CHECK(ticks(ex, r, 3) == std::vector<S>{S::Running, S::Running, S::Failure});
    CHECK(r.log == std::vector<std::string>{"start 0", "start 0"});
  }
  SECTION("a success ends it; -1 retries forever") {
    TreeExecutor ex(decorated(NodeKind::RetryUntilSuccessful, -1), 1);
    CHECK(ticks(ex, r, 5) == std::vector<S>(5, S::Running));
    r.outcome[0] = S::Success;
    CHECK(ticks(ex, r, 1) == std::vector<S>{S::Success});
  }
}

TEST_CASE("Repeat ticks a succeeded child again num_cycles times", "[bt][decorators]") {
  Runner r;
  r.duration[0] = 1;
  TreeExecutor ex(decorated(NodeKind::Repeat, 2), 1);
  CHECK(ticks(ex, r, 3) == std::vector<S>{S::Running, S::Running, S::Success});
  CHECK(r.log == std::vector<std::string>{"start 0", "start 0"});
  r.outcome[0] = S::Failure;  // a failure ends the repetition
  r.log.clear();
  CHECK(ticks(ex, r, 2) == std::vector<S>{S::Running, S::Failure});
  TreeExecutor none(decorated(NodeKind::Repeat, 0), 1);
  CHECK(ticks(none, r, 1) == std::vector<S>{S::Success});  // 0 cycles: the child is not ticked
}

TEST_CASE("Timeout counts ticks at the executor's rate and halts its running child",
          "[bt][decorators]") {
  Runner r;
  r.duration[0] = 10;
  // 100 ms at 20 Hz: two ticks after the one that started it.
  TreeExecutor ex(decorated(NodeKind::Timeout, 100), 1, 20.0);
  CHECK(ticks(ex, r, 3) == std::vector<S>{S::Running, S::Running, S::Failure});
  CHECK(r.log == std::vector<std::string>{"start 0", "halt 0"});
  CHECK(ex.last_tick().halted.size() == 1);
  // The same 100 ms at 50 Hz are five ticks; msec 0 never times out (BT.CPP starts no timer).
  TreeExecutor fast(decorated(NodeKind::Timeout, 100), 1, 50.0);
  CHECK(ticks(fast, r, 6) ==
        std::vector<S>{S::Running, S::Running, S::Running, S::Running, S::Running, S::Failure});
  TreeExecutor never(decorated(NodeKind::Timeout, 0), 1, 50.0);
  CHECK(ticks(never, r, 11).back() == S::Success);
  // A child done in time: its status, and the clock starts again.
  r.duration[0] = 1;
  CHECK(ticks(ex, r, 2) == std::vector<S>{S::Running, S::Success});
  // run_tree refuses an executor made for another rate.
  RunOptions opt;
  opt.tick_hz = 30.0;
  CHECK_THROWS_AS(run_tree(
                      ex, r, 1, [](double*) {}, [](double) {}, opt),
                  LogicError);
}

TEST_CASE("SequenceWithMemory keeps its place after a failure", "[bt][decorators]") {
  BehaviorTree t;
  const NodeId a = t.add_action(0, "a0");
  const NodeId b = t.add_action(1, "a1");
  t.root = t.add_control(NodeKind::SequenceWithMemory, {a, b});
  Runner r;
  r.outcome[1] = S::Failure;
  TreeExecutor ex(t, 1);
  // a0 succeeds at once: BT.CPP yields RUNNING before a1; a1 fails, and the
  // next tick starts a1 again, not a0.
  CHECK(ticks(ex, r, 3) == std::vector<S>{S::Running, S::Failure, S::Failure});
  CHECK(r.log == std::vector<std::string>{"start 0", "start 1", "start 1"});
  r.outcome[1] = S::Success;
  CHECK(ticks(ex, r, 1) == std::vector<S>{S::Success});
  CHECK(ticks(ex, r, 1) == std::vector<S>{S::Running});  // from the start again
  CHECK(r.log.back() == "start 0");
}

TEST_CASE("validate checks a decorator's one child and its port's range", "[bt][decorators]") {
  BehaviorTree t = decorated(NodeKind::Repeat, -2);
  CHECK_THROWS_AS(t.validate(), LogicError);
  t = decorated(NodeKind::Timeout, -1);
  CHECK_THROWS_AS(t.validate(), LogicError);
  t = decorated(NodeKind::ForceSuccess, 0);
  const NodeId second = t.add_action(1, "a1");
  t.node(t.root).children.push_back(second);
  CHECK_THROWS_AS(t.validate(), LogicError);
}

TEST_CASE("the engine sees an action through the decorators a hand edit wraps it in",
          "[bt][decorators]") {
  // ReactiveFallback(post, Sequence(ReactiveSequence(pre, Retry(Timeout(a)))))
  BehaviorTree t;
  const NodeId post = t.add_condition(Condition{0, Range{0, 1}}, "x");
  const NodeId pre = t.add_condition(Condition{1, Range{0, 1}}, "y");
  BtNode timeout;
  timeout.kind = NodeKind::Timeout;
  timeout.param = 500;
  timeout.children = {t.add_action(0, "a")};
  BtNode retry;
  retry.kind = NodeKind::RetryUntilSuccessful;
  retry.param = 2;
  retry.children = {t.add(timeout)};
  BtNode inverter;
  inverter.kind = NodeKind::Inverter;
  const NodeId negated = t.add_condition(Condition{1, Range{2, 3}}, "y");
  inverter.children = {negated};
  const NodeId guard =
      t.add_control(NodeKind::ReactiveSequence, {pre, t.add(inverter), t.add(retry)});
  const NodeId fb =
      t.add_control(NodeKind::ReactiveFallback, {post, t.add_control(NodeKind::Sequence, {guard})});
  t.root = fb;
  CHECK(subtree_action(t, fb) == 0);
  const auto ctx = classify_conditions(t);
  CHECK(ctx[static_cast<std::size_t>(post)].role == ConditionRole::Post);
  CHECK(ctx[static_cast<std::size_t>(pre)].role == ConditionRole::Pre);
  CHECK(ctx[static_cast<std::size_t>(pre)].action == 0);
  // Below an Inverter the range is not the model's: the engine leaves it.
  CHECK(ctx[static_cast<std::size_t>(negated)].role == ConditionRole::Other);
}

TEST_CASE("decorators export with BT.CPP's port names and import back", "[bt_xml][decorators]") {
  BehaviorTree t;
  std::vector<NodeId> kids;
  const std::vector<std::pair<NodeKind, long>> kinds{
      {NodeKind::Inverter, 0}, {NodeKind::ForceSuccess, 0},          {NodeKind::ForceFailure, 0},
      {NodeKind::Repeat, 3},   {NodeKind::RetryUntilSuccessful, -1}, {NodeKind::Timeout, 1500}};
  for (const auto& [kind, param] : kinds) {
    BtNode d;
    d.kind = kind;
    d.param = param;
    d.children = {t.add_action(0, "grasp")};
    kids.push_back(t.add(d));
  }
  kids.push_back(t.add_condition(Condition{0, Range{0, 0.5}}, "x"));
  t.root = t.add_control(NodeKind::SequenceWithMemory, kids, "edited");
  const std::string xml = to_btcpp_xml(t, {"x"}, {"grasp"});
  CHECK(xml.find("<Repeat num_cycles=\"3\">") != std::string::npos);
  CHECK(xml.find("<RetryUntilSuccessful num_attempts=\"-1\">") != std::string::npos);
  CHECK(xml.find("<Timeout msec=\"1500\">") != std::string::npos);
  CHECK(xml.find("<SequenceWithMemory name=\"edited\">") != std::string::npos);
  BehaviorTree back = from_btcpp_xml(xml, "t.xml");
  CHECK(shape(back, back.root) == shape(t.compacted(), 0));
  bind_names(back, {"x"}, {"grasp"}, "t.xml");
  CHECK(to_btcpp_xml(back, {"x"}, {"grasp"}) == xml);  // byte-identical
  // The ports are checked like any other.
  CHECK_THAT(import_error("<root BTCPP_format=\"4\"><BehaviorTree ID=\"M\"><Repeat "
                          "num_cycles=\"two\"><grasp/></Repeat></BehaviorTree>" +
                          kModel + "</root>")
                 .message(),
             Catch::Contains("num_cycles=\"two\" is not an integer"));
  CHECK_THAT(import_error("<root BTCPP_format=\"4\"><BehaviorTree ID=\"M\"><Timeout><grasp/>"
                          "</Timeout></BehaviorTree>" +
                          kModel + "</root>")
                 .message(),
             Catch::Contains("<Timeout> needs msec"));
}

TEST_CASE("a SubTree is inlined with its ports remapped when the file is loaded",
          "[bt_xml][decorators]") {
  const std::string xml = R"(<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <SubTree ID="Check" f="dis_a" top="0.5"/>
      <SubTree ID="Outer" lim="0.25"/>
      <Decorator ID="ForceSuccess"><release/></Decorator>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Check">
    <RangeCondition feature="{f}" lo="0" hi="{top}"/>
  </BehaviorTree>
  <BehaviorTree ID="Outer">
    <Fallback>
      <SubTree ID="Check" f="dis_b" top="{lim}"/>
      <SubTree ID="Auto" _autoremap="true"/>
    </Fallback>
  </BehaviorTree>
  <BehaviorTree ID="Auto">
    <Sequence>
      <RangeCondition feature="dis_c" lo="-1" hi="{lim}"/>
      <SubTree ID="Grab"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Grab">
    <pick object="{=}"/>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="release"/>
    <Action ID="pick"><input_port name="object"/></Action>
    <SubTree ID="Grab"><input_port name="object" default="cube"/></SubTree>
  </TreeNodesModel>
</root>
)";
  const BehaviorTree t = from_btcpp_xml(xml, "edited.xml");
  CHECK(shape(t, t.root) ==
        "Sequence:[RangeCondition:(dis_a 0 0.5),Fallback:[RangeCondition:(dis_b 0 0.25),"
        "Sequence:[RangeCondition:(dis_c -1 0.25),Action:(pick(object=cube))]],"
        "ForceSuccess:[Action:(release)]]");
  // Where an inlined node came from, for messages.
  CHECK(t.node(1).origin == "SubTree Check at edited.xml:4");
  // BT.CPP's WriteTreeToXML names no main tree and writes a subtree once per
  // use: the main tree is the one no SubTree uses, equal copies are one.
  const std::string no_main = R"(<root BTCPP_format="4">
<BehaviorTree ID="Part" _fullpath="a"><release/></BehaviorTree>
<BehaviorTree ID="Top"><Sequence><SubTree ID="Part"/><SubTree ID="Part"/></Sequence></BehaviorTree>
<BehaviorTree ID="Part" _fullpath="b"><release/></BehaviorTree>
)" + kModel + "</root>";
  const BehaviorTree u = from_btcpp_xml(no_main, "w.xml");
  CHECK(u.id == "Top");
  CHECK(shape(u, u.root) == "Sequence:[Action:(release),Action:(release)]");
}

TEST_CASE("what the runtime cannot execute is an error naming it, its line and what is supported",
          "[bt_xml][decorators]") {
  const std::string head = "<root BTCPP_format=\"4\" main_tree_to_execute=\"M\">\n";
  const std::string tail = kModel + "</root>\n";
  // A SubTree that includes itself, through another tree.
  InputError e = import_error(head +
                              "<BehaviorTree ID=\"M\">\n<SubTree ID=\"A\"/>\n</BehaviorTree>\n"
                              "<BehaviorTree ID=\"A\">\n<Sequence>\n<SubTree ID=\"B\"/>\n"
                              "</Sequence>\n</BehaviorTree>\n<BehaviorTree ID=\"B\">\n"
                              "<SubTree ID=\"A\"/>\n</BehaviorTree>\n" +
                              tail);
  CHECK(e.where().line == 11);
  CHECK_THAT(e.message(),
             Catch::Contains("includes itself: M (line 2) -> A (line 3) -> B (line 7) -> A"));
  e = import_error(head + "<BehaviorTree ID=\"M\">\n<SubTree ID=\"Nope\"/>\n</BehaviorTree>\n" +
                   tail);
  CHECK(e.where().line == 3);
  CHECK_THAT(e.message(), Catch::Contains("names no <BehaviorTree> of this file (M)"));
  // A port read from the blackboard that only the running tree could set.
  e = import_error(head +
                   "<BehaviorTree ID=\"M\">\n<Sequence>\n<RangeCondition feature=\"x\" lo=\"0\" "
                   "hi=\"{limit}\"/>\n</Sequence>\n</BehaviorTree>\n" +
                   tail);
  CHECK(e.where().line == 4);
  CHECK_THAT(e.message(), Catch::Contains("port hi=\"{limit}\" reads blackboard entry 'limit'"));
  CHECK_THAT(e.message(), Catch::Contains("supported: a literal"));
  // A BT.CPP node the runtime does not tick, and a script.
  e = import_error(head +
                   "<BehaviorTree ID=\"M\">\n<Parallel>\n<grasp/>\n</Parallel>\n"
                   "</BehaviorTree>\n" +
                   tail);
  CHECK(e.where().line == 3);
  CHECK_THAT(e.message(), Catch::Contains("<Parallel> is a BehaviorTree.CPP node that ilbert's "
                                          "runtime does not execute (supported: Sequence"));
  CHECK_THAT(e.message(), Catch::Contains("RetryUntilSuccessful, Repeat, Timeout, SubTree"));
  e = import_error(head + "<BehaviorTree ID=\"M\">\n<grasp _skipIf=\"done\"/>\n</BehaviorTree>\n" +
                   tail);
  CHECK_THAT(e.message(), Catch::Contains("_skipIf is a BehaviorTree.CPP script"));
}

TEST_CASE("action indices come from the pipeline's list, never TreeNodesModel's order",
          "[bt_xml][decorators]") {
  const std::string tree =
      "<root BTCPP_format=\"4\"><BehaviorTree ID=\"M\"><Sequence><release/><grasp/>"
      "</Sequence></BehaviorTree>";
  const std::string sorted = tree + kModel + "</root>";  // alphabetical, as BT.CPP writes it
  const std::string reversed =
      tree +
      "<TreeNodesModel><Action ID=\"release\"/><Action ID=\"grasp\"/></TreeNodesModel></root>";
  const std::vector<std::string> actions{"release", "grasp"};  // the pipeline's order
  for (const std::string& xml : {sorted, reversed}) {
    BehaviorTree t = from_btcpp_xml(xml, "t.xml");
    bind_names(t, {}, actions, "t.xml");
    CHECK(t.node(t.node(t.root).children[0]).action == 0);
    CHECK(t.node(t.node(t.root).children[0]).action_name == "release");
    CHECK(t.node(t.node(t.root).children[1]).action == 1);
    // Export declares the pipeline's order whatever the file had.
    const std::string out = to_btcpp_xml(t, {}, actions);
    CHECK(out.find("<Action ID=\"release\"/>") < out.find("<Action ID=\"grasp\"/>"));
  }
}

TEST_CASE("a Timeout that runs out and a Retry out of attempts are reported as the cause",
          "[bt][decorators]") {
  Runner r;
  r.duration[0] = 10;
  TreeExecutor timeout(decorated(NodeKind::Timeout, 100), 1, 20.0);
  ticks(timeout, r, 2);
  CHECK(timeout.last_tick().failed_decorators.empty());
  ticks(timeout, r, 1);  // the third tick: the Timeout halts a0 and fails
  REQUIRE(timeout.last_tick().failed_decorators.size() == 1);
  CHECK(describe_decorator_failure(timeout.tree(), timeout.last_tick().failed_decorators[0]) ==
        "the Timeout (100 ms) around a0 ran out");
  ticks(timeout, r, 1);  // started again: not a failure of its own
  CHECK(timeout.last_tick().failed_decorators.empty());

  r.duration[0] = 0;
  r.outcome[0] = S::Failure;
  TreeExecutor retry(decorated(NodeKind::RetryUntilSuccessful, 2), 1);
  CHECK(ticks(retry, r, 2) == std::vector<S>{S::Running, S::Failure});
  REQUIRE(retry.last_tick().failed_decorators.size() == 1);
  CHECK(describe_decorator_failure(retry.tree(), retry.last_tick().failed_decorators[0]) ==
        "the RetryUntilSuccessful (2 attempts) around a0 ran out of attempts");
  // A child that fails on its own inside a Timeout: not the decorator's doing.
  TreeExecutor quick(decorated(NodeKind::Timeout, 100), 1, 20.0);
  CHECK(ticks(quick, r, 1) == std::vector<S>{S::Failure});
  CHECK(quick.last_tick().failed_decorators.empty());
}
