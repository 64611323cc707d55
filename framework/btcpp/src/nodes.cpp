// RangeCondition and RequestFeatures for BehaviorTree.CPP 4 (see nodes.hpp).
#include "ilbert_btcpp/nodes.hpp"

#include <algorithm>
#include <cmath>

namespace ilbert::btcpp {

namespace {

/// Marks the two node types as ilbert_btcpp's in the factory's manifests, so
/// a second register_nodes can tell them from someone else's.
constexpr const char* kMarker = "ilbert_btcpp";
BT::KeyValueVector marker() { return {{kMarker, "1"}}; }

bool ours(const BT::BehaviorTreeFactory& factory, const std::string& id) {
  const auto it = factory.manifests().find(id);
  if (it == factory.manifests().end()) return false;
  for (const auto& kv : it->second.metadata)
    if (kv.first == kMarker) return true;
  throw BT::LogicError("ilbert::btcpp::register_nodes: the factory has a node type '", id,
                       "' that is not ilbert_btcpp's; ilbert's trees need theirs");
}

/// The values of the last RequestFeatures, shared by a factory's nodes.
struct Snapshot {
  std::shared_ptr<FeatureSource> source;
  std::vector<std::string> names;
  std::vector<double> values;
  bool requested = false;
};

class RequestFeatures : public BT::SyncActionNode {
 public:
  RequestFeatures(const std::string& name, const BT::NodeConfig& config,
                  std::shared_ptr<Snapshot> snapshot)
      : BT::SyncActionNode(name, config), snapshot_(std::move(snapshot)) {}
  static BT::PortsList providedPorts() { return {}; }
  static BT::KeyValueVector metadata() { return marker(); }

  BT::NodeStatus tick() override {
    snapshot_->values.assign(snapshot_->names.size(), std::nan(""));
    snapshot_->source->request(snapshot_->values);
    snapshot_->requested = true;
    return BT::NodeStatus::SUCCESS;
  }

 private:
  std::shared_ptr<Snapshot> snapshot_;
};

class RangeCondition : public BT::ConditionNode {
 public:
  RangeCondition(const std::string& name, const BT::NodeConfig& config,
                 std::shared_ptr<Snapshot> snapshot)
      : BT::ConditionNode(name, config), snapshot_(std::move(snapshot)) {
    // The ports are literal in bt.xml: resolve them once, at creation, so a
    // typo fails when the tree is loaded, not at the first tick.
    const auto feature = getInput<std::string>("feature");
    const auto lo = getInput<double>("lo");
    const auto hi = getInput<double>("hi");
    if (!feature || !lo || !hi)
      throw BT::RuntimeError("RangeCondition '", name, "': ",
                             !feature ? feature.error()
                             : !lo    ? lo.error()
                                      : hi.error());
    const auto& names = snapshot_->names;
    const auto it = std::find(names.begin(), names.end(), *feature);
    if (it == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      throw BT::RuntimeError("RangeCondition: feature '", *feature,
                             "' is not one of the feature source's (", known, ")");
    }
    index_ = static_cast<std::size_t>(it - names.begin());
    lo_ = *lo;
    hi_ = *hi;
  }

  static BT::PortsList providedPorts() {
    return {BT::InputPort<std::string>("feature", "condition feature name"),
            BT::InputPort<double>("lo", "lower bound (inclusive)"),
            BT::InputPort<double>("hi", "upper bound (inclusive)")};
  }
  static BT::KeyValueVector metadata() { return marker(); }

  BT::NodeStatus tick() override {
    if (!snapshot_->requested)
      throw BT::LogicError(
          "RangeCondition ticked before any RequestFeatures: the root of an "
          "ilbert tree requests the features first");
    const double v = snapshot_->values[index_];
    return v >= lo_ && v <= hi_ ? BT::NodeStatus::SUCCESS : BT::NodeStatus::FAILURE;
  }

 private:
  std::shared_ptr<Snapshot> snapshot_;
  std::size_t index_ = 0;
  double lo_ = 0, hi_ = 0;
};

}  // namespace

void register_nodes(BT::BehaviorTreeFactory& factory, std::shared_ptr<FeatureSource> source) {
  if (!source) throw BT::LogicError("ilbert::btcpp::register_nodes: no feature source");
  // Again on the same factory: the new source replaces the old one for the
  // trees created from now on (a tree holds its nodes' snapshot).
  for (const char* id : {"RequestFeatures", "RangeCondition"})
    if (ours(factory, id)) factory.unregisterBuilder(id);
  auto snapshot = std::make_shared<Snapshot>();
  snapshot->names = source->names();
  snapshot->source = std::move(source);
  factory.registerNodeType<RequestFeatures>("RequestFeatures", snapshot);
  factory.registerNodeType<RangeCondition>("RangeCondition", snapshot);
}

}  // namespace ilbert::btcpp
