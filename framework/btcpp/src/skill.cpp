// SkillAction and register_skill's ports (see skill.hpp).
#include "ilbert_btcpp/skill.hpp"

#include <algorithm>

namespace ilbert::btcpp {

SkillAction::SkillAction(const std::string& name, const BT::NodeConfig& config)
    : BT::StatefulActionNode(name, config) {
  const BT::TreeNodeManifest* m = config.manifest;
  const auto it = m ? std::find_if(m->metadata.begin(), m->metadata.end(),
                                   [](const auto& kv) { return kv.first == kRolesKey; })
                    : BT::KeyValueVector::const_iterator{};
  if (!m || it == m->metadata.end())
    throw BT::LogicError("SkillAction '", name,
                         "': its node type was not registered with "
                         "ilbert::btcpp::register_skill (which declares the roles)");
  std::string rest = it->second;
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    roles_.push_back(rest.substr(0, comma));
    rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
  }
}

std::string SkillAction::role(const std::string& role) const {
  if (std::find(roles_.begin(), roles_.end(), role) == roles_.end()) {
    std::string known;
    for (const auto& r : roles_) known += (known.empty() ? "" : ", ") + r;
    throw BT::RuntimeError("skill node '", name(), "': '", role, "' is not one of its roles (",
                           known, ")");
  }
  auto v = getInput<std::string>(role);
  if (!v) throw BT::RuntimeError("skill node '", name(), "': role ", role, ": ", v.error());
  return *v;
}

std::string SkillAction::action() const {
  // The manifest, not registrationName(): BT.CPP sets that after the
  // builder returns, and a substitution rule may have renamed the node.
  std::string out = config().manifest->registration_ID + "(";
  for (std::size_t i = 0; i < roles_.size(); ++i)
    out += (i ? "," : "") + roles_[i] + "=" + role(roles_[i]);
  return out + ")";
}

BT::PortsList role_ports(const std::vector<std::string>& roles) {
  BT::PortsList ports;
  for (const auto& r : roles) ports.insert(BT::InputPort<std::string>(r, "the skill's role " + r));
  return ports;
}

}  // namespace ilbert::btcpp
