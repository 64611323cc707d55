// BehaviorTree.CPP 4 XML: writer and a small reader for the subset we emit.
// The rules we follow are the brief's "BehaviorTree.CPP 4 XML" section.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "bt/xml_reader.hpp"
#include "ilbert/bt_export.hpp"
#include "ilbert/error.hpp"

namespace ilbert {

std::string format_double(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, res.ptr);
}

namespace {

constexpr std::string_view kEveryTick = "every_tick";
using bt_detail::kGuardPrefix;

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

// A name an action cannot have: BT.CPP's own node types and XML elements, ilbert's nodes.
bool is_builtin(const std::string& s) {
  static const char* names[] = {"RangeCondition", "RequestFeatures", "Action", "Condition",
                                "Decorator",      "Control",         "root",   "BehaviorTree",
                                "TreeNodesModel", "include"};
  return bt_detail::is_btcpp_builtin(s) ||
         std::any_of(std::begin(names), std::end(names), [&](const char* n) { return s == n; });
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string feature_name(const BtNode& n, const std::vector<std::string>& names) {
  const int f = n.condition.feature;
  return f >= 0 && f < static_cast<int>(names.size()) ? names[static_cast<std::size_t>(f)]
                                                      : n.feature;
}

std::string action_name(const BtNode& n, const std::vector<std::string>& names) {
  return n.action >= 0 && n.action < static_cast<int>(names.size())
             ? names[static_cast<std::size_t>(n.action)]
             : n.action_name;
}

// A skill's binding "pick(object=cube_a,on=x)" as its node ID and ports.
struct Bound {
  std::string id;
  std::vector<std::pair<std::string, std::string>> ports;
};
std::optional<Bound> split_bound(const std::string& name) {
  const auto open = name.find('(');
  if (open == std::string::npos || name.back() != ')') return std::nullopt;
  Bound b{name.substr(0, open), {}};
  std::string rest = name.substr(open + 1, name.size() - open - 2);
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    const std::string item = rest.substr(0, comma);
    const auto eq = item.find('=');
    if (eq == std::string::npos) return std::nullopt;
    b.ports.emplace_back(item.substr(0, eq), item.substr(eq + 1));
    rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
  }
  return b;
}

// BehaviorTree.CPP reads features only when RequestFeatures is ticked, and a
// plain Sequence root (with memory) ticks it once and then resumes at its
// running child. ilbert's runtime reads the features before every tick. So
// the root Sequence(RequestFeatures, rest...) is written as
// ReactiveSequence(RequestFeatures, Sequence(rest...)): RequestFeatures runs
// on every tick, the inner Sequence keeps the resume-at-running-child
// behaviour, and only the last child of the ReactiveSequence can be RUNNING.
BehaviorTree wrap_request_features(const BehaviorTree& tree, const std::vector<RootGuard>& guards) {
  const BtNode& root = tree.node(tree.root);
  const bool planned = root.kind == NodeKind::Sequence && root.children.size() >= 2 &&
                       tree.node(root.children.front()).kind == NodeKind::RequestFeatures;
  if (!planned && guards.empty()) return tree;
  BehaviorTree out = tree;
  std::vector<NodeId> top;
  if (planned) top.push_back(root.children.front());
  for (const auto& g : guards) {
    BtNode n;
    n.kind = NodeKind::RangeCondition;
    n.name = std::string(kGuardPrefix) + g.name;
    n.description = g.description;
    n.feature = g.feature;
    n.condition = Condition{-1, g.range};
    top.push_back(out.add(std::move(n)));
  }
  if (planned) {
    const std::vector<NodeId> rest(root.children.begin() + 1, root.children.end());
    top.push_back(out.add_control(NodeKind::Sequence, rest, root.name));
  } else {
    top.push_back(tree.root);
  }
  out.root = out.add_control(NodeKind::ReactiveSequence, top, std::string(kEveryTick));
  return out;
}

}  // namespace

std::string to_btcpp_xml(const BehaviorTree& planned, const std::vector<std::string>& feature_names,
                         const std::vector<std::string>& action_names,
                         const std::vector<RootGuard>& guards,
                         const std::map<std::string, std::string>& motions) {
  planned.validate();
  const BehaviorTree tree = wrap_request_features(planned, guards);
  if (!is_identifier(tree.id)) throw LogicError("tree ID '" + tree.id + "' is not an identifier");
  std::vector<std::string> declared;
  for (const auto& a : action_names) declared.push_back(a);
  bool request_features = false;
  for (NodeId id : tree.preorder()) {
    const BtNode& n = tree.node(id);
    if (n.kind == NodeKind::RequestFeatures) request_features = true;
    if (n.kind != NodeKind::Action) continue;
    const std::string a = action_name(n, action_names);
    if (std::find(declared.begin(), declared.end(), a) == declared.end()) declared.push_back(a);
  }
  // A skill's bindings share one node ID, their role values are its input
  // ports (<pick object="cube_a"/>).
  std::vector<std::pair<std::string, std::vector<std::string>>> ids;  // ID, ports
  std::set<std::string> with_motion;                                  // IDs
  for (const auto& a : declared) {
    std::string id = a;
    std::vector<std::string> ports;
    if (const auto b = split_bound(a)) {
      id = b->id;
      for (const auto& [k, v] : b->ports) {
        if (!is_identifier(k) || k == "name")
          throw LogicError("action '" + a + "': role '" + k + "' cannot be a port name");
        ports.push_back(k);
      }
    }
    if (!is_identifier(id) || is_builtin(id))
      throw LogicError("action name '" + a +
                       "' cannot be a BehaviorTree.CPP node ID (use letters, digits, _)");
    if (motions.count(a)) with_motion.insert(id);
    auto same = std::find_if(ids.begin(), ids.end(), [&](const auto& x) { return x.first == id; });
    if (same == ids.end())
      ids.emplace_back(id, ports);
    else if (same->second != ports)
      throw LogicError("action '" + a + "' has other roles than the other bindings of '" + id +
                       "'");
  }

  // The main tree, then one <BehaviorTree> per SubTree the import kept
  // (BtNode::subtree): a node marked so is written as <SubTree ID=../> and
  // its subtree as that tree. Two instances of one ID that no longer agree
  // (refinement edited one) get IDs of their own: ID, ID_2, ...
  std::vector<std::pair<std::string, std::string>> bodies;  // tree ID, its XML
  auto body = [&](auto&& self, NodeId top) -> std::string {
    std::string xml;
    // Iterative pre-order with explicit close tags, one element per line.
    struct Item {
      NodeId id;
      int depth;
      bool close;
    };
    std::vector<Item> stack{{top, 2, false}};
    while (!stack.empty()) {
      const Item it = stack.back();
      stack.pop_back();
      const BtNode& n = tree.node(it.id);
      const std::string indent(static_cast<std::size_t>(2 * it.depth), ' ');
      if (it.id != top && !n.subtree.empty() && !it.close) {
        const std::string inner = self(self, it.id);
        std::string id = n.subtree;
        for (int k = 2;; ++k) {
          auto same = std::find_if(bodies.begin(), bodies.end(),
                                   [&](const auto& b) { return b.first == id; });
          if (id != tree.id && same == bodies.end()) {
            bodies.emplace_back(id, inner);
            break;
          }
          if (same != bodies.end() && same->second == inner) break;
          id = n.subtree + "_" + std::to_string(k);
        }
        xml += indent + "<SubTree ID=\"" + escape(id) + "\"/>\n";
        continue;
      }
      std::string tag =
          n.kind == NodeKind::Action ? action_name(n, action_names) : node_kind_name(n.kind);
      std::string ports;
      if (n.kind == NodeKind::Action) {
        if (auto m = motions.find(tag); m != motions.end())
          ports += std::string(" ") + kMotionPort + "=\"" + escape(m->second) + "\"";
        if (const auto b = split_bound(tag)) {
          tag = b->id;
          for (const auto& [k, v] : b->ports) ports += " " + k + "=\"" + escape(v) + "\"";
        }
      }
      if (it.close) {
        xml += indent + "</" + tag + ">\n";
        continue;
      }
      std::string attrs;
      if (!n.name.empty()) attrs += " name=\"" + escape(n.name) + "\"";
      attrs += ports;
      if (!n.description.empty()) attrs += " _description=\"" + escape(n.description) + "\"";
      if (const char* port = decorator_port(n.kind))
        attrs += std::string(" ") + port + "=\"" + std::to_string(n.param) + "\"";
      if (n.kind == NodeKind::RangeCondition)
        attrs += " feature=\"" + escape(feature_name(n, feature_names)) + "\" lo=\"" +
                 format_double(n.condition.range.lo) + "\" hi=\"" +
                 format_double(n.condition.range.hi) + "\"";
      if (n.children.empty()) {
        xml += indent + "<" + tag + attrs + "/>\n";
        continue;
      }
      xml += indent + "<" + tag + attrs + ">\n";
      stack.push_back({it.id, it.depth, true});
      for (auto c = n.children.rbegin(); c != n.children.rend(); ++c)
        stack.push_back({*c, it.depth + 1, false});
    }
    return xml;
  };
  const std::string main_body = body(body, tree.root);

  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<root BTCPP_format=\"4\" main_tree_to_execute=\"" + tree.id + "\">\n";
  out += "  <BehaviorTree ID=\"" + tree.id + "\">\n" + main_body + "  </BehaviorTree>\n";
  for (const auto& [id, xml] : bodies)
    out += "  <BehaviorTree ID=\"" + escape(id) + "\">\n" + xml + "  </BehaviorTree>\n";
  out += "  <TreeNodesModel>\n";
  out += "    <Condition ID=\"RangeCondition\">\n";
  out +=
      "      <input_port name=\"feature\" type=\"std::string\">condition feature "
      "name</input_port>\n";
  out += "      <input_port name=\"lo\" type=\"double\">lower bound (inclusive)</input_port>\n";
  out += "      <input_port name=\"hi\" type=\"double\">upper bound (inclusive)</input_port>\n";
  out += "    </Condition>\n";
  if (request_features) out += "    <Action ID=\"RequestFeatures\"/>\n";
  for (const auto& [id, port_names] : ids) {
    if (with_motion.count(id)) {
      out += "    <Action ID=\"" + id + "\">\n";
      out += std::string("      <input_port name=\"") + kMotionPort +
             "\" type=\"std::string\">learned motion (motions.yaml)</input_port>\n";
      for (const auto& k : port_names)
        out += "      <input_port name=\"" + k + "\" type=\"std::string\"/>\n";
      out += "    </Action>\n";
      continue;
    }
    if (port_names.empty()) {
      out += "    <Action ID=\"" + id + "\"/>\n";
      continue;
    }
    out += "    <Action ID=\"" + id + "\">\n";
    for (const auto& k : port_names)
      out += "      <input_port name=\"" + k + "\" type=\"std::string\"/>\n";
    out += "    </Action>\n";
  }
  out += "  </TreeNodesModel>\n";
  out += "</root>\n";
  return out;
}

}  // namespace ilbert
