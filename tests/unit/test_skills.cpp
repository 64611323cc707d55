// Skills with parameters (issue 12): an action declared once with roles
// expands into one bound action per binding, features declared with roles
// into families; the learner pools every binding's occurrences into one
// model read on each binding's own features; bt.xml carries the binding as
// BehaviorTree.CPP ports.
#include <catch2/catch.hpp>
#include <cmath>

#include "ilbert/bt_export.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert_conditions/condition_learning.hpp"
#include "support/test_util.hpp"

using namespace ilbert;

namespace {
const char* kSkillPipeline = R"(ilbert: 1
task: pick_any
entities:
  objects: [cube_a, cube_b]
  hand: [hand.wrist, hand.thumb, hand.index]
features:
  - {name: dis_fingers, kind: distance, of: [hand.thumb, hand.index]}
  - {name: "dis_hand_{object}", kind: distance, of: [hand.wrist, "{object}"], roles: {object: [cube_a, cube_b]}}
actions:
  - name: reach
    roles: {object: [cube_a, cube_b]}
    primitive: move_to
    params: {target: "{object}", offset: [0, 0, 0.02]}
    info: Move the open gripper to {object}.
stages:
  segmenter: {plugin: ground_truth_labels}
)";
}  // namespace

TEST_CASE("a skill and a feature family expand per binding", "[pipeline][skills]") {
  test::TempDir dir("skills");
  test::write_text(dir / "p.yaml", kSkillPipeline);
  const Pipeline p = load_pipeline(dir / "p.yaml", nullptr);
  REQUIRE(p.features.size() == 3);
  CHECK(p.features[1].name == "dis_hand_cube_a");
  CHECK(p.features[2].of == std::vector<std::string>{"hand.wrist", "cube_b"});
  CHECK(p.features[2].family == "dis_hand_{object}");
  REQUIRE(p.actions.size() == 2);
  CHECK(p.actions[0].name == "reach(object=cube_a)");
  CHECK(p.actions[1].skill == "reach");
  CHECK(p.actions[1].params["target"].as<std::string>() == "cube_b");
  CHECK(p.actions[1].info == "Move the open gripper to cube_b.");

  std::string bad = kSkillPipeline;
  bad.replace(bad.find("\"dis_hand_{object}\""), 19, "dis_hand");
  test::write_text(dir / "bad.yaml", bad);
  CHECK_THROWS_WITH(load_pipeline(dir / "bad.yaml", nullptr),
                    Catch::Contains("must name its role {object}"));
  std::string unknown = kSkillPipeline;
  unknown.replace(unknown.find("target: \"{object}\""), 18, "target: \"{thing}\"");
  test::write_text(dir / "unknown.yaml", unknown);
  CHECK_THROWS_WITH(load_pipeline(dir / "unknown.yaml", nullptr),
                    Catch::Contains("names {thing}, not one of its roles"));
}

TEST_CASE("every binding of a skill feeds one model, read on its own features",
          "[conditions][skills]") {
  using namespace conditions;
  // reach(object=cube_a) shown twice, reach(object=cube_b) once: the hand
  // closes in on the bound cube; the other cube's distance is anything.
  const std::vector<std::string> names{"dis_hand_cube_a", "dis_hand_cube_b"};
  auto demo = [&](const std::string& id, int bound, double other) {
    Demonstration d;
    d.id = id;
    d.features.names = names;
    d.features.values.resize(40, 2);
    for (int r = 0; r < 40; ++r) {
      const double s = r / 39.0;
      d.features.values(r, bound) = 0.4 * (1 - s * s * (3 - 2 * s)) + 0.001 * std::sin(r);
      d.features.values(r, 1 - bound) = other;
    }
    d.segments = {{bound == 0 ? "reach(object=cube_a)" : "reach(object=cube_b)", 0, 39}};
    return d;
  };
  const std::vector<Demonstration> demos{demo("d1", 0, 0.3), demo("d2", 1, 0.5),
                                         demo("d3", 0, 0.2)};
  LearnerParams p;
  p.goal = GoalMode::LastAction;
  p.goal_at_start = GoalAtStart::Warn;
  ConditionLearning l(p);
  l.set_roles({{"reach(object=cube_a)", "reach", {{"object", "cube_a"}}},
               {"reach(object=cube_b)", "reach", {{"object", "cube_b"}}}},
              {{"dis_hand_cube_a", "dis_hand_{object}", {{"object", "cube_a"}}},
               {"dis_hand_cube_b", "dis_hand_{object}", {{"object", "cube_b"}}}});
  const TaskModel m = l.learn(demos);
  REQUIRE(m.actions.size() == 2);
  const ActionModel* a = m.find_action("reach(object=cube_a)");
  const ActionModel* b = m.find_action("reach(object=cube_b)");
  REQUIRE(a);
  REQUIRE(b);
  // One model: the same ranges, each on its binding's feature only.
  REQUIRE(a->post.size() == 1);
  REQUIRE(b->post.size() == 1);
  CHECK(a->post[0].feature == 0);
  CHECK(b->post[0].feature == 1);
  CHECK(a->post[0].range == b->post[0].range);
  CHECK(a->pre.size() == 1);  // the other cube's distance is no condition of it
  REQUIRE(l.report().size() == 1);
  CHECK(l.report()[0].action == "reach");
  CHECK(l.report()[0].occurrences == 3);
}

TEST_CASE("bt.xml writes a binding as ports and reads it back", "[bt_xml][skills]") {
  BehaviorTree t;
  const NodeId c = t.add_condition(Condition{0, Range{0, 0.02}}, "dis_hand_cube_b");
  const NodeId a = t.add_action(1, "reach(object=cube_b)");
  t.root = t.add_control(NodeKind::ReactiveSequence, {c, a});
  const std::vector<std::string> actions{"reach(object=cube_a)", "reach(object=cube_b)"};
  const std::string xml = to_btcpp_xml(t, {"dis_hand_cube_b"}, actions);
  CHECK(xml.find("<reach object=\"cube_b\"/>") != std::string::npos);
  CHECK(xml.find("<Action ID=\"reach\">") != std::string::npos);
  CHECK(xml.find("<input_port name=\"object\"") != std::string::npos);
  BehaviorTree back = from_btcpp_xml(xml, "bt.xml");
  bind_names(back, {"dis_hand_cube_b"}, actions, "bt.xml");
  CHECK(back.same_shape(t));
  CHECK(to_btcpp_xml(back, {"dis_hand_cube_b"}, actions) == xml);
  const std::string missing = std::string(xml).replace(xml.find(" object=\"cube_b\""), 16, "");
  CHECK_THROWS_WITH(from_btcpp_xml(missing, "bt.xml"), Catch::Contains("needs port object"));
}

TEST_CASE("a grasp closing onto each object's own width is learned though starts and ends overlap",
          "[conditions][skills]") {
  using namespace conditions;
  // One finger distance for both bindings. A person opens the hand only a
  // little beyond the object, by a different amount each time: the wide
  // object's ends (0.063) lie above the thin one's starts (0.050) and above
  // one of its own starts (0.0585), so neither the pooled nor a binding's
  // start and end clusters are apart, and the change (m1 about 0.2) is
  // below eq. 6's threshold. Every single grasp closes the hand, though.
  const double thin[3][2] = {{0.053, 0.044}, {0.050, 0.044}, {0.057, 0.038}};
  const double wide[3][2] = {{0.0585, 0.051}, {0.075, 0.063}, {0.071, 0.050}};
  auto demo = [&](int k) {
    Demonstration d;
    d.id = "d" + std::to_string(k + 1);
    d.features.names = {"fingers"};
    d.features.values.resize(60, 1);
    for (int r = 0; r < 60; ++r) {
      const double(&g)[2] = r < 30 ? thin[k] : wide[k];
      const double s = (r % 30) / 29.0;
      d.features.values(r, 0) = g[0] + (g[1] - g[0]) * s * s * (3 - 2 * s) + 0.0002 * std::sin(r);
    }
    d.segments = {{"grasp(object=thin)", 0, 29}, {"grasp(object=wide)", 30, 59}};
    return d;
  };
  LearnerParams p;
  p.goal = GoalMode::LastAction;
  p.goal_at_start = GoalAtStart::Warn;
  ConditionLearning l(p);
  l.set_roles({{"grasp(object=thin)", "grasp", {{"object", "thin"}}},
               {"grasp(object=wide)", "grasp", {{"object", "wide"}}}},
              {});
  const TaskModel m = l.learn({demo(0), demo(1), demo(2)});
  REQUIRE(l.report().size() == 1);
  REQUIRE(l.report()[0].features.size() == 1);
  CHECK_FALSE(l.report()[0].features[0].paper);
  CHECK(l.report()[0].features[0].consistent);
  for (const char* name : {"grasp(object=thin)", "grasp(object=wide)"}) {
    const ActionModel* a = m.find_action(name);
    REQUIRE(a);
    REQUIRE(a->post.size() == 1);
    CHECK(a->post[0].feature == 0);
  }
}

TEST_CASE("a missed grasp that the person tries again is left out of the grasp's conditions",
          "[conditions]") {
  using namespace conditions;
  // Three demonstrations of reach, grasp, place; in the first the person's
  // hand closes on nothing and opens again, reaches again and grasps. The
  // missed grasp ends with the hand open: with it, the grasp's end values
  // would span open and closed.
  struct Piece {
    const char* action;
    double fingers[2], hand[2], at[2];
  };
  const Piece reach{"reach", {0.13, 0.13}, {0.4, 0.1}, {0.5, 0.5}};
  const Piece grasp{"grasp", {0.13, 0.04}, {0.1, 0.1}, {0.5, 0.5}};
  const Piece missed{"grasp", {0.13, 0.125}, {0.1, 0.1}, {0.5, 0.5}};
  const Piece again{"reach", {0.13, 0.13}, {0.12, 0.1}, {0.5, 0.5}};
  const Piece place{"place", {0.04, 0.04}, {0.1, 0.1}, {0.5, 0.0}};
  auto demo = [](int k, const std::vector<Piece>& pieces) {
    Demonstration d;
    d.id = "d" + std::to_string(k + 1);
    d.features.names = {"fingers", "hand", "at"};
    d.features.values.resize(30 * static_cast<long>(pieces.size()), 3);
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      const Piece& p = pieces[i];
      for (int r = 0; r < 30; ++r) {
        const double s = r / 29.0, w = s * s * (3 - 2 * s);
        const long row = 30 * static_cast<long>(i) + r;
        const double noise = 0.0003 * std::sin(row + k);
        d.features.values(row, 0) = p.fingers[0] + (p.fingers[1] - p.fingers[0]) * w + noise;
        d.features.values(row, 1) = p.hand[0] + (p.hand[1] - p.hand[0]) * w + noise;
        d.features.values(row, 2) = p.at[0] + (p.at[1] - p.at[0]) * w + noise;
      }
      d.segments.push_back({p.action, 30 * static_cast<int>(i), 30 * static_cast<int>(i) + 29});
    }
    return d;
  };
  LearnerParams p;
  p.goal = GoalMode::LastAction;
  p.goal_at_start = GoalAtStart::Warn;
  ConditionLearning l(p);
  const TaskModel m = l.learn({demo(0, {reach, missed, again, grasp, place}),
                               demo(1, {reach, grasp, place}), demo(2, {reach, grasp, place})});
  CHECK(m.sequences[0] == std::vector<std::string>{"reach", "grasp", "place"});
  const ActionModel* g = m.find_action("grasp");
  REQUIRE(g);
  const Condition* closed = find_condition(g->post, 0);
  REQUIRE(closed);
  CHECK(closed->range.hi < 0.08);
  const ActionModel* put = m.find_action("place");
  REQUIRE(put);
  const Condition* holding = find_condition(put->pre, 0);
  REQUIRE(holding);
  CHECK(holding->range.hi < 0.08);
}
