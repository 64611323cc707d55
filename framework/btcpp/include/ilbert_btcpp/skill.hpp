// A pipeline skill as one BehaviorTree.CPP node type: the skill's roles are
// the node's input ports, so <place object="cube" bin="bin_a"/> of bt.xml
// loads and the node knows which binding it runs.
//
//   class Place : public ilbert::btcpp::SkillAction {
//    public:
//     using SkillAction::SkillAction;
//     BT::NodeStatus onStart() override { robot.place(role("object"), role("bin")); ... }
//     ...
//   };
//   ilbert::btcpp::register_skill<Place>(factory, "place", {"object", "bin"});
//
// A skill's bindings are named skill(role=value,...) in the pipeline (its
// `roles:` in declared order, docs/pipeline.md); bt.xml writes each as the
// skill's node with one port per role. BT.CPP keeps ports in a hash map and
// WriteTreeToXML writes them alphabetically: the roles' order is kept here,
// in the node type's manifest, so action() names the binding as the
// pipeline does whatever the order of the attributes.
#pragma once

#include <behaviortree_cpp/bt_factory.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace ilbert::btcpp {

class SkillAction : public BT::StatefulActionNode {
 public:
  /// Reads the roles from the node type's manifest (register_skill); throws
  /// BT::LogicError when the type was registered some other way.
  SkillAction(const std::string& name, const BT::NodeConfig& config);

  /// The roles, in the pipeline's order.
  const std::vector<std::string>& roles() const { return roles_; }
  /// The value bt.xml gives `role` (e.g. "cube"). Throws BT::RuntimeError
  /// naming the node and the role when it is not a role or has no value.
  std::string role(const std::string& role) const;
  /// The binding as the pipeline names it: "place(object=cube,bin=bin_a)".
  std::string action() const;

  /// The manifest's metadata key that carries the roles (comma-separated).
  static constexpr const char* kRolesKey = "ilbert_roles";

 private:
  std::vector<std::string> roles_;
};

/// The input ports of a skill's roles (strings).
BT::PortsList role_ports(const std::vector<std::string>& roles);

/// Registers `T` (a SkillAction) as node type `skill` with one input port
/// per role; `args` are passed to T's constructor after (name, config), as
/// BT.CPP's registerNodeType does. Throws BT::BehaviorTreeException if
/// `skill` is registered already (BT.CPP's rule), BT::LogicError if `roles`
/// is empty or holds a name twice.
template <typename T, typename... Args>
void register_skill(BT::BehaviorTreeFactory& factory, const std::string& skill,
                    const std::vector<std::string>& roles, Args... args) {
  static_assert(std::is_base_of_v<SkillAction, T>,
                "register_skill: T must derive from ilbert::btcpp::SkillAction");
  static_assert(std::is_constructible_v<T, const std::string&, const BT::NodeConfig&, Args...>,
                "register_skill: T needs a constructor (name, config, args...)");
  std::string joined;
  for (const auto& r : roles) joined += (joined.empty() ? "" : ",") + r;
  BT::TreeNodeManifest manifest{
      BT::NodeType::ACTION, skill, role_ports(roles), {{SkillAction::kRolesKey, joined}}};
  if (manifest.ports.size() != roles.size() || roles.empty())
    throw BT::LogicError("register_skill(", skill, "): the roles (", joined,
                         ") must be one or more distinct names");
  factory.registerBuilder(manifest, [args...](const std::string& name, const BT::NodeConfig& cfg) {
    return std::make_unique<T>(name, cfg, args...);
  });
}

}  // namespace ilbert::btcpp
