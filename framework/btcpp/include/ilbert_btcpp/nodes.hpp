// The learned tree inside BehaviorTree.CPP 4: the node types ilbert's bt.xml
// uses besides the robot's own actions (RangeCondition, RequestFeatures),
// bound to a feature source the application supplies.
//
//   auto features = std::make_shared<MyPerception>();      // a FeatureSource
//   BT::BehaviorTreeFactory factory;
//   ilbert::btcpp::register_nodes(factory, features);
//   factory.registerNodeType<MoveToTrash>("move_to_trash");  // your actions
//   ilbert::btcpp::register_skill<Pick>(factory, "pick", {"object"});  // skills (skill.hpp)
//   auto tree = factory.createTreeFromFile("model/bt.xml");
//   while (tree.tickExactlyOnce() == BT::NodeStatus::RUNNING) ...
//
// RequestFeatures (the first child of the exported root, ticked on every root
// tick) asks the source for the current values; every RangeCondition then
// reads its feature from that snapshot: SUCCESS iff lo <= value <= hi, as in
// ilbert's runtime (a NaN value fails). The library depends on BT.CPP only,
// not on the ilbert kernel. docs/btcpp.md has a complete example.
#pragma once

#include <behaviortree_cpp/bt_factory.h>

#include <memory>
#include <string>
#include <vector>

namespace ilbert::btcpp {

/// Where the tree's features come from: the application's perception (poses
/// of the task's entities turned into the pipeline's features).
class FeatureSource {
 public:
  virtual ~FeatureSource() = default;
  /// The features' names (the pipeline's `features:` names that bt.xml's
  /// RangeConditions refer to), in the order request() fills them. Read once
  /// when a tree is created.
  virtual std::vector<std::string> names() const = 0;
  /// Fills `values` (resized to names().size()) with the current values;
  /// called by RequestFeatures on every root tick. Throwing aborts the tick
  /// (BT.CPP propagates it out of tickOnce as a BT::NodeExecutionError).
  virtual void request(std::vector<double>& values) = 0;
};

/// Registers "RangeCondition" and "RequestFeatures" with `factory`, both
/// reading `source`. A RangeCondition whose feature the source does not name
/// throws BT::RuntimeError at tree creation, naming the feature and the known
/// ones; one ticked before any RequestFeatures throws BT::LogicError, which
/// BT.CPP 4.10 wraps: the application's tickOnce() sees a
/// BT::NodeExecutionError naming the node (so does an exception of request()).
/// Called again on the same factory, the new source replaces the old one for
/// the trees created from then on (a tree keeps its own); a RangeCondition or
/// RequestFeatures the factory has of someone else's is a BT::LogicError.
void register_nodes(BT::BehaviorTreeFactory& factory, std::shared_ptr<FeatureSource> source);

}  // namespace ilbert::btcpp
