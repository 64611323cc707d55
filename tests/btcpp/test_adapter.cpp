// ilbert_btcpp's API as an application uses it (issue 31): register_nodes
// called again rebinds the feature source, a skill node reads its binding
// by role name whatever the attributes' order, PoseFeatures computes
// ilbert's distance features from positions.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "ilbert_btcpp/nodes.hpp"
#include "ilbert_btcpp/pose_features.hpp"
#include "ilbert_btcpp/skill.hpp"

namespace bt = ilbert::btcpp;

namespace {

class Fixed : public bt::FeatureSource {
 public:
  explicit Fixed(double v) : v_(v) {}
  std::vector<std::string> names() const override { return {"f"}; }
  void request(std::vector<double>& values) override { values = {v_}; }

 private:
  double v_;
};

const char* kRange = R"(<root BTCPP_format="4"><BehaviorTree ID="T"><Sequence>
  <RequestFeatures/><RangeCondition feature="f" lo="0" hi="1"/></Sequence></BehaviorTree></root>)";

class Recorder : public bt::SkillAction {
 public:
  Recorder(const std::string& name, const BT::NodeConfig& config, std::vector<std::string>* log)
      : bt::SkillAction(name, config), log_(log) {}
  BT::NodeStatus onStart() override {
    log_->push_back(action());
    return BT::NodeStatus::SUCCESS;
  }
  BT::NodeStatus onRunning() override { return BT::NodeStatus::SUCCESS; }
  void onHalted() override {}

 private:
  std::vector<std::string>* log_;
};

}  // namespace

TEST_CASE("register_nodes again rebinds the source; someone else's RangeCondition is an error",
          "[btcpp][adapter]") {
  BT::BehaviorTreeFactory factory;
  bt::register_nodes(factory, std::make_shared<Fixed>(5.0));
  auto first = factory.createTreeFromText(kRange);
  bt::register_nodes(factory, std::make_shared<Fixed>(0.5));  // no "already registered"
  auto second = factory.createTreeFromText(kRange);
  CHECK(first.tickExactlyOnce() == BT::NodeStatus::FAILURE);  // keeps the source it had
  CHECK(second.tickExactlyOnce() == BT::NodeStatus::SUCCESS);

  BT::BehaviorTreeFactory other;
  other.registerSimpleCondition("RangeCondition",
                                [](BT::TreeNode&) { return BT::NodeStatus::SUCCESS; },
                                {BT::InputPort<std::string>("feature")});
  CHECK_THROWS_WITH(bt::register_nodes(other, std::make_shared<Fixed>(0.5)),
                    Catch::Contains("not ilbert_btcpp's"));
}

TEST_CASE("a RangeCondition before RequestFeatures reaches the application as NodeExecutionError",
          "[btcpp][adapter]") {
  BT::BehaviorTreeFactory factory;
  bt::register_nodes(factory, std::make_shared<Fixed>(0.5));
  auto tree = factory.createTreeFromText(R"(<root BTCPP_format="4"><BehaviorTree ID="T">
    <RangeCondition feature="f" lo="0" hi="1"/></BehaviorTree></root>)");
  CHECK_THROWS_AS(tree.tickExactlyOnce(), BT::NodeExecutionError);
  CHECK_THROWS_AS(factory.createTreeFromText(R"(<root BTCPP_format="4"><BehaviorTree ID="T">
    <RangeCondition feature="g" lo="0" hi="1"/></BehaviorTree></root>)"),
                  BT::RuntimeError);
}

TEST_CASE("a skill node names its binding in the roles' order, whatever the ports' order",
          "[btcpp][adapter]") {
  BT::BehaviorTreeFactory factory;
  std::vector<std::string> log;
  bt::register_skill<Recorder>(factory, "place", {"object", "bin"}, &log);
  // BT.CPP's WriteTreeToXML writes the ports sorted: bin first.
  auto tree = factory.createTreeFromText(R"(<root BTCPP_format="4"><BehaviorTree ID="T">
    <Sequence><place bin="bin_a" object="cube"/><place object="can" bin="bin_b"/></Sequence>
    </BehaviorTree></root>)");
  CHECK(tree.tickExactlyOnce() == BT::NodeStatus::SUCCESS);
  CHECK(log ==
        std::vector<std::string>{"place(object=cube,bin=bin_a)", "place(object=can,bin=bin_b)"});
  // A port no role has is BT.CPP's error at creation; so is a role missing at the tick.
  CHECK_THROWS(factory.createTreeFromText(R"(<root BTCPP_format="4"><BehaviorTree ID="T">
    <place object="cube" lid="x"/></BehaviorTree></root>)"));
  auto missing = factory.createTreeFromText(R"(<root BTCPP_format="4"><BehaviorTree ID="T">
    <place object="cube"/></BehaviorTree></root>)");
  CHECK_THROWS_WITH(missing.tickExactlyOnce(), Catch::Contains("role bin"));
  CHECK_THROWS_AS(bt::register_skill<Recorder>(factory, "drop", {"object", "object"}, &log),
                  BT::LogicError);
  // A SkillAction registered without its roles says how to register it.
  BT::BehaviorTreeFactory plain;
  plain.registerNodeType<Recorder>("pick", bt::role_ports({"object"}), &log);
  CHECK_THROWS_WITH(plain.createTreeFromText(R"(<root BTCPP_format="4"><BehaviorTree ID="T">
    <pick object="cube"/></BehaviorTree></root>)"),
                    Catch::Contains("register_skill"));
}

TEST_CASE("PoseFeatures computes distance, distance_xy and distance_z from positions",
          "[btcpp][adapter]") {
  std::map<std::string, bt::Position> at{{"hand.wrist", {0.3, 0.4, 0.5}},
                                         {"trash", {0.0, 0.0, 0.1}}};
  int asked = 0;
  bt::PoseFeatures source({{"d", "distance", "hand.wrist", "trash"},
                           {"dxy", "distance_xy", "hand.wrist", "trash"},
                           {"dz", "distance_z", "trash", "hand.wrist"}},
                          [&](const std::string& e) {
                            ++asked;
                            return at.at(e);
                          });
  CHECK(source.names() == std::vector<std::string>{"d", "dxy", "dz"});
  std::vector<double> v;
  source.request(v);
  REQUIRE(v.size() == 3);
  CHECK(v[0] == Approx(std::sqrt(0.09 + 0.16 + 0.16)));
  CHECK(v[1] == Approx(0.5));
  CHECK(v[2] == Approx(-0.4));
  CHECK(asked == 2);  // once per entity, not per feature
  CHECK_THROWS_WITH(bt::PoseFeatures({{"v", "velocity", "trash", "trash"}},
                                     [](const std::string&) { return bt::Position{}; }),
                    Catch::Contains("velocity"));
}
