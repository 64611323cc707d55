// Reading bt.xml: what to_btcpp_xml writes, what BehaviorTree.CPP 4's
// Tree::WriteTreeToXML writes (plain and with Groot2's metadata), and what a
// user writes by hand in BT.CPP's format: the node types ilbert's runtime
// ticks (NodeKind), <SubTree> inlined with its port remapping resolved when
// the file is loaded. Anything else is an InputError naming the construct,
// its line and what is supported.
#include <algorithm>
#include <cerrno>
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

namespace {

using bt_detail::is_btcpp_builtin;
using bt_detail::kGuardPrefix;
using bt_detail::parse_number;
using bt_detail::XmlElement;
using bt_detail::XmlReader;

// What the runtime ticks, for the error messages.
constexpr const char* kSupportedNodes =
    "Sequence, Fallback, ReactiveSequence, ReactiveFallback, SequenceWithMemory, Inverter, "
    "ForceSuccess, ForceFailure, RetryUntilSuccessful, Repeat, Timeout, SubTree, "
    "RangeCondition, RequestFeatures and the task's actions";
constexpr const char* kSupportedPorts =
    "a literal, or {key} of an entry an enclosing <SubTree> sets: key=\"literal\", "
    "key=\"{parent_key}\", key=\"{=}\" or _autoremap=\"true\" from a parent that has it";

// BT.CPP 4's attributes that start with '_'. Metadata (what WriteTreeToXML
// adds for Groot2) is dropped; the description is the node's info; the
// pre/post-condition scripts need BT.CPP's scripting language and a
// blackboard, which ilbert's runtime does not have.
enum class Special { NotSpecial, Metadata, Description, Script, Unknown };
Special special_attribute(const std::string& key) {
  if (key.empty() || key[0] != '_') return Special::NotSpecial;
  if (key == "_uid" || key == "_fullpath" || key == "_fullPath") return Special::Metadata;
  if (key == "_description") return Special::Description;
  static const char* scripts[] = {"_skipIf",    "_successIf", "_failureIf", "_while",
                                  "_onSuccess", "_onFailure", "_onHalted",  "_post"};
  if (std::any_of(std::begin(scripts), std::end(scripts), [&](const char* n) { return key == n; }))
    return Special::Script;
  return Special::Unknown;
}

// The inverse of to_btcpp_xml's wrapping, so every reader of a model sees the
// planner's shape whether the file was written before or after the wrapping.
BehaviorTree unwrap_request_features(BehaviorTree tree) {
  const BtNode& root = tree.node(tree.root);
  if (root.kind != NodeKind::ReactiveSequence || root.children.size() < 2) return tree;
  const bool rf = tree.node(root.children.front()).kind == NodeKind::RequestFeatures;
  const size_t last = root.children.size() - 1;
  size_t guards = 0;
  for (size_t i = rf ? 1 : 0; i < last; ++i) {
    const BtNode& g = tree.node(root.children[i]);
    if (g.kind != NodeKind::RangeCondition || g.name.rfind(kGuardPrefix, 0) != 0) return tree;
    ++guards;
  }
  const BtNode& inner = tree.node(root.children[last]);
  if (rf) {
    if (inner.kind != NodeKind::Sequence) return tree;
    std::vector<NodeId> kids{root.children.front()};
    kids.insert(kids.end(), inner.children.begin(), inner.children.end());
    tree.root = tree.add_control(NodeKind::Sequence, kids, inner.name);
  } else {
    if (guards == 0) return tree;
    tree.root = root.children[last];
  }
  return tree.compacted();
}

bool is_pointer(const std::string& v) {
  return v.size() >= 2 && v.front() == '{' && v.back() == '}';
}

// Two elements alike but for Groot2's metadata (WriteTreeToXML writes one
// <BehaviorTree> per SubTree instance, so an ID used twice comes twice).
bool same_content(const XmlElement& a, const XmlElement& b) {
  auto plain = [](const XmlElement& e) {
    std::vector<std::pair<std::string, std::string>> out;
    for (const auto& kv : e.attrs)
      if (special_attribute(kv.first) != Special::Metadata) out.push_back(kv);
    std::sort(out.begin(), out.end());
    return out;
  };
  if (a.name != b.name || plain(a) != plain(b) || a.children.size() != b.children.size())
    return false;
  for (std::size_t i = 0; i < a.children.size(); ++i)
    if (!same_content(a.children[i], b.children[i])) return false;
  return true;
}

/// The blackboard entries known when the file is loaded: what <SubTree>
/// remapping sets to a literal (the main tree's blackboard is the
/// application's, empty here).
using Entries = std::map<std::string, std::string>;

class Importer {
 public:
  explicit Importer(const std::string& file) : file_(file) {}

  BehaviorTree run(std::string_view text, bool as_written);

 private:
  SourceLocation where(const XmlElement& e) const { return {file_, e.line, e.column}; }
  void read_models(const XmlElement& model);
  const XmlElement& pick_main(const XmlElement& doc);
  void check_attrs(const XmlElement& e, const std::vector<std::string>& allowed) const;
  std::string port(const XmlElement& e, const std::string& key, const Entries& bb) const;
  long integer_port(const XmlElement& e, const std::string& key, const Entries& bb, long min) const;
  NodeId build(const XmlElement& e, const Entries& bb, const std::string& origin);
  NodeId inline_subtree(const XmlElement& e, const Entries& bb);

  std::string file_;
  std::vector<std::string> actions_;  // declared Action IDs, in order
  // Actions with a `motion` port: the reference to their learned motion
  // (motions.yaml), which the model folder's motions carry, not the tree.
  std::set<std::string> motion_port_;
  std::map<std::string, std::vector<std::string>> ports_;  // a skill's input ports, in order
  // <SubTree ID> models: their ports and defaults ("" = none).
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> subtree_ports_;
  std::map<std::string, const XmlElement*> trees_;
  std::vector<std::pair<std::string, int>> expanding_;  // SubTree IDs being inlined, their lines
  BehaviorTree tree_;
};

void Importer::read_models(const XmlElement& model) {
  for (const auto& m : model.children) {
    const std::string* id = m.attr("ID");
    if (!id) throw InputError(where(m), "<" + m.name + "> in TreeNodesModel needs an ID");
    // The task's actions; BT.CPP's own nodes (add_builtin_models) are not.
    if (m.name == "Action" && *id != "RequestFeatures" && !is_btcpp_builtin(*id))
      actions_.push_back(*id);
    for (const auto& p : m.children) {
      const std::string* pn = p.attr("name");
      if (!pn || p.name != "input_port") continue;
      if (m.name == "SubTree") {
        const std::string* def = p.attr("default");
        subtree_ports_[*id].emplace_back(*pn, def ? *def : "");
      } else if (*pn == kMotionPort && m.name == "Action") {
        motion_port_.insert(*id);
      } else {
        ports_[*id].push_back(*pn);
      }
    }
  }
}

const XmlElement& Importer::pick_main(const XmlElement& doc) {
  std::vector<const XmlElement*> order;
  for (const auto& c : doc.children) {
    if (c.name == "BehaviorTree") {
      const std::string* id = c.attr("ID");
      if (!id) throw InputError(where(c), "<BehaviorTree> needs an ID");
      for (const auto& [k, v] : c.attrs)
        if (k != "ID" && special_attribute(k) != Special::Metadata &&
            special_attribute(k) != Special::Description)
          throw InputError(where(c), "unknown attribute " + k + " of <BehaviorTree>");
      if (c.children.size() != 1)
        throw InputError(where(c), "a BehaviorTree must have exactly one root node");
      auto [it, fresh] = trees_.emplace(*id, &c);
      if (!fresh && !same_content(*it->second, c))
        throw InputError(where(c), "a second <BehaviorTree ID=\"" + *id +
                                       "\"> that differs from the one of line " +
                                       std::to_string(it->second->line));
      if (fresh) order.push_back(&c);
    } else if (c.name == "TreeNodesModel") {
      read_models(c);
    } else if (c.name == "include") {
      throw InputError(where(c),
                       "<include> of another file is not supported: put every "
                       "<BehaviorTree> into this file");
    } else {
      throw InputError(where(c), "unexpected <" + c.name + "> under <root>");
    }
  }
  if (const std::string* main_id = doc.attr("main_tree_to_execute")) {
    auto it = trees_.find(*main_id);
    if (it == trees_.end())
      throw InputError(where(doc), "no BehaviorTree with ID '" + *main_id + "'");
    return *it->second;
  }
  if (order.empty()) throw InputError(where(doc), "no BehaviorTree");
  if (order.size() == 1) return *order.front();
  // Tree::WriteTreeToXML names no main tree: it is the one no SubTree uses.
  std::vector<std::string> used;
  auto collect = [&](auto&& self, const XmlElement& e) -> void {
    if (e.name == "SubTree")
      if (const std::string* id = e.attr("ID")) used.push_back(*id);
    for (const auto& ch : e.children) self(self, ch);
  };
  for (const XmlElement* t : order) collect(collect, *t);
  const XmlElement* main = nullptr;
  for (const XmlElement* t : order) {
    if (std::find(used.begin(), used.end(), *t->attr("ID")) != used.end()) continue;
    if (main)
      throw InputError(where(*t), "several trees no <SubTree> uses (" + *main->attr("ID") + ", " +
                                      *t->attr("ID") + ") and no main_tree_to_execute");
    main = t;
  }
  if (!main)
    throw InputError(where(doc), "no main_tree_to_execute, and every tree is used as a SubTree");
  return *main;
}

void Importer::check_attrs(const XmlElement& e, const std::vector<std::string>& allowed) const {
  for (const auto& attr : e.attrs) {
    const std::string& k = attr.first;  // not a structured binding: clang 14 cannot capture one
    switch (special_attribute(k)) {
      case Special::Metadata:
      case Special::Description:
        continue;
      case Special::Script:
        throw InputError(where(e), "<" + e.name + ">: " + k +
                                       " is a BehaviorTree.CPP script, which ilbert's runtime "
                                       "cannot execute (supported: _description, and the "
                                       "metadata _uid and _fullpath, which are ignored)");
      case Special::Unknown:
        throw InputError(where(e), "<" + e.name + ">: unknown attribute " + k +
                                       " (supported: _description, _uid, _fullpath)");
      case Special::NotSpecial:
        break;
    }
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
      throw InputError(where(e), "<" + e.name + "> has no port '" + k + "'");
  }
}

// A port's value with {key} resolved from what the enclosing SubTrees set.
std::string Importer::port(const XmlElement& e, const std::string& key, const Entries& bb) const {
  const std::string* v = e.attr(key);
  if (!v) throw InputError(where(e), "<" + e.name + "> needs " + key);
  if (!is_pointer(*v)) return *v;
  const std::string entry = *v == "{=}" ? key : v->substr(1, v->size() - 2);
  if (auto it = bb.find(entry); it != bb.end()) return it->second;
  throw InputError(where(e), "<" + e.name + ">: port " + key + "=\"" + *v +
                                 "\" reads blackboard entry '" + entry +
                                 "', which is only set while the tree runs; ilbert resolves "
                                 "ports when it loads the tree (supported: " +
                                 kSupportedPorts + ")");
}

long Importer::integer_port(const XmlElement& e, const std::string& key, const Entries& bb,
                            long min) const {
  const std::string v = port(e, key, bb);
  errno = 0;
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || end != v.c_str() + v.size() || errno == ERANGE || n < min)
    throw InputError(where(e), "<" + e.name + ">: " + key + "=\"" + v + "\" is not an integer" +
                                   (min < 0 ? " >= -1 (-1: forever)" : " >= 0"));
  return n;
}

NodeId Importer::inline_subtree(const XmlElement& e, const Entries& bb) {
  const std::string* id = e.attr("ID");
  if (!id) throw InputError(where(e), "<SubTree> needs an ID");
  if (!e.children.empty()) throw InputError(where(e), "<SubTree> cannot have children");
  const auto target = trees_.find(*id);
  if (target == trees_.end()) {
    std::string known;
    for (const auto& [k, t] : trees_) known += (known.empty() ? "" : ", ") + k;
    throw InputError(where(e), "<SubTree ID=\"" + *id +
                                   "\"> names no <BehaviorTree> of this file (" + known + ")");
  }
  for (const auto& [open, line] : expanding_)
    if (open == *id) {
      std::string chain;
      for (const auto& [k, l] : expanding_) chain += k + " (line " + std::to_string(l) + ") -> ";
      throw InputError(where(e), "<SubTree ID=\"" + *id + "\"> includes itself: " + chain + *id +
                                     "; a tree cannot contain itself");
    }
  // The subtree's blackboard (BT.CPP's xml_parsing.cpp): each port attribute
  // remaps an entry of the parent ({key}, {=}) or sets a literal; with
  // _autoremap the subtree sees every entry of the parent, unless a literal
  // is set (BT.CPP then turns autoremapping off).
  Entries inner;
  bool autoremap = false, literal = false;
  std::vector<std::string> remapped;
  for (const auto& [k, raw] : e.attrs) {
    if (k == "ID" || k == "name") continue;
    if (k == "_autoremap") {
      if (raw != "true" && raw != "false" && raw != "1" && raw != "0")
        throw InputError(where(e), "<SubTree>: _autoremap=\"" + raw + "\" is not true or false");
      autoremap = raw == "true" || raw == "1";
      continue;
    }
    const Special sp = special_attribute(k);
    if (sp == Special::Metadata || sp == Special::Description) continue;
    if (sp != Special::NotSpecial)
      throw InputError(where(e), "<SubTree>: " + k +
                                     " is not supported on a SubTree (supported: ID, name, "
                                     "_autoremap, port remapping, _description, _uid, _fullpath)");
    remapped.push_back(k);
    const std::string v = raw == "{=}" ? "{" + k + "}" : raw;
    if (!is_pointer(v)) {
      inner[k] = v;
      literal = true;
    } else if (auto it = bb.find(v.substr(1, v.size() - 2)); it != bb.end()) {
      inner[k] = it->second;
    }
  }
  // The subtree model's defaults for ports the instance does not remap.
  if (auto m = subtree_ports_.find(*id); m != subtree_ports_.end())
    for (const auto& [name, def] : m->second) {
      if (std::find(remapped.begin(), remapped.end(), name) != remapped.end() || autoremap)
        continue;
      if (def.empty())
        throw InputError(where(e), "<SubTree ID=\"" + *id + "\"> does not remap port '" + name +
                                       "', which its TreeNodesModel declares without a default");
      if (!is_pointer(def)) {
        inner[name] = def;
        literal = true;
      } else if (auto it = bb.find(def.substr(1, def.size() - 2)); it != bb.end()) {
        inner[name] = it->second;
      }
    }
  if (autoremap && !literal)
    for (const auto& [k, v] : bb) inner.emplace(k, v);
  expanding_.emplace_back(*id, e.line);
  const XmlElement& body = target->second->children.front();
  const NodeId root =
      build(body, inner, "SubTree " + *id + " at " + file_ + ":" + std::to_string(e.line));
  expanding_.pop_back();
  // Remembered, so the tree is written back with the user's split
  // (to_btcpp_xml); a SubTree that is just another SubTree keeps the inner.
  if (BtNode& r = tree_.node(root); r.subtree.empty()) r.subtree = *id;
  return root;
}

NodeId Importer::build(const XmlElement& e, const Entries& bb, const std::string& origin) {
  if (e.name == "SubTree") return inline_subtree(e, bb);
  std::string kind = e.name;
  const std::string* id_attr = e.attr("ID");
  if ((kind == "Action" || kind == "Condition" || kind == "Decorator" || kind == "Control") &&
      id_attr)
    kind = *id_attr;
  BtNode n;
  n.origin = origin;
  n.read_at = {e.line, e.column};
  // BT.CPP names an unnamed instance after its type (WriteTreeToXML writes
  // name="RangeCondition"): that is no name.
  if (const std::string* name = e.attr("name"); name && *name != kind) n.name = *name;
  if (const std::string* info = e.attr("_description")) n.description = *info;
  static const std::map<std::string, NodeKind> inner_nodes{
      {"Sequence", NodeKind::Sequence},
      {"Fallback", NodeKind::Fallback},
      {"ReactiveSequence", NodeKind::ReactiveSequence},
      {"ReactiveFallback", NodeKind::ReactiveFallback},
      {"SequenceWithMemory", NodeKind::SequenceWithMemory},
      {"Inverter", NodeKind::Inverter},
      {"ForceSuccess", NodeKind::ForceSuccess},
      {"ForceFailure", NodeKind::ForceFailure},
      {"RetryUntilSuccessful", NodeKind::RetryUntilSuccessful},
      {"Repeat", NodeKind::Repeat},
      {"Timeout", NodeKind::Timeout}};
  const bool explicit_form = kind != e.name;
  if (auto c = inner_nodes.find(kind); c != inner_nodes.end()) {
    n.kind = c->second;
    const char* param = decorator_port(n.kind);
    std::vector<std::string> allowed{"name"};
    if (explicit_form) allowed.push_back("ID");
    if (param) allowed.push_back(param);
    check_attrs(e, allowed);
    if (param) n.param = integer_port(e, param, bb, n.kind == NodeKind::Timeout ? 0 : -1);
    if (e.children.empty()) throw InputError(where(e), "<" + kind + "> has no children");
    if (is_decorator(n.kind) && e.children.size() != 1)
      throw InputError(where(e), "<" + kind + "> must have exactly one child");
    for (const auto& ch : e.children) n.children.push_back(build(ch, bb, origin));
    return tree_.add(std::move(n));
  }
  // BT.CPP's other nodes (Parallel, Script, Delay, ...) are valid BT.CPP 4
  // but nothing ilbert's runtime can tick: say so, not "unknown" or "a leaf".
  if (is_btcpp_builtin(kind))
    throw InputError(where(e), "<" + kind +
                                   "> is a BehaviorTree.CPP node that ilbert's runtime does not "
                                   "execute (supported: " +
                                   kSupportedNodes + ")");
  if (!e.children.empty())
    throw InputError(where(e), "<" + e.name + "> is a leaf and cannot have children");
  if (kind == "RangeCondition") {
    if (explicit_form)
      check_attrs(e, {"ID", "name", "feature", "lo", "hi"});
    else
      check_attrs(e, {"name", "feature", "lo", "hi"});
    n.kind = NodeKind::RangeCondition;
    n.feature = port(e, "feature", bb);
    // The bounds after remapping, parsed as parse_number does.
    XmlElement bounds = e;
    bounds.attrs = {{"lo", port(e, "lo", bb)}, {"hi", port(e, "hi", bb)}};
    n.condition.range = Range{parse_number(bounds, "lo", file_), parse_number(bounds, "hi", file_)};
    if (std::isnan(n.condition.range.lo) || std::isnan(n.condition.range.hi) ||
        n.condition.range.lo > n.condition.range.hi)
      throw InputError(where(e), "<RangeCondition> of " + n.feature + ": range [" +
                                     *bounds.attr("lo") + ", " + *bounds.attr("hi") +
                                     "] is not ordered (lo <= hi)");
    return tree_.add(std::move(n));
  }
  if (kind == "RequestFeatures") {
    explicit_form ? check_attrs(e, {"ID", "name"}) : check_attrs(e, {"name"});
    n.kind = NodeKind::RequestFeatures;
    return tree_.add(std::move(n));
  }
  const auto declared = std::find(actions_.begin(), actions_.end(), kind);
  if (declared == actions_.end() && !(explicit_form && e.name == "Action"))
    throw InputError(where(e), "unknown node type '" + kind +
                                   "' (not a built-in node and not declared as an Action "
                                   "in TreeNodesModel; supported: " +
                                   kSupportedNodes + ")");
  n.kind = NodeKind::Action;
  n.action_name = kind;
  n.action = -1;  // bind_names: never the order of TreeNodesModel (BT.CPP sorts it)
  if (auto p = ports_.find(kind); p != ports_.end()) {
    // A skill's binding: its ports name it, pick(object=cube_a); the
    // index comes from bind_names.
    std::string bound = kind + "(";
    for (std::size_t i = 0; i < p->second.size(); ++i) {
      if (!e.attr(p->second[i]))
        throw InputError(where(e), "<" + e.name + "> needs port " + p->second[i]);
      bound += (i ? "," : "") + p->second[i] + "=" + port(e, p->second[i], bb);
    }
    n.action_name = bound + ")";
    std::vector<std::string> allowed = p->second;
    allowed.push_back("name");
    if (explicit_form) allowed.push_back("ID");
    if (motion_port_.count(kind)) allowed.push_back(kMotionPort);
    check_attrs(e, allowed);
    return tree_.add(std::move(n));
  }
  std::vector<std::string> allowed{"name"};
  if (explicit_form) allowed.push_back("ID");
  if (motion_port_.count(kind)) allowed.push_back(kMotionPort);
  check_attrs(e, allowed);
  return tree_.add(std::move(n));
}

BehaviorTree Importer::run(std::string_view text, bool as_written) {
  XmlReader reader(text, file_);
  const XmlElement doc = reader.document();
  if (doc.name != "root") throw InputError(where(doc), "the document element must be <root>");
  if (const std::string* fmt = doc.attr("BTCPP_format"); fmt && *fmt != "4")
    throw InputError(where(doc), "BTCPP_format=\"" + *fmt + "\" is not supported (only 4)");
  for (const auto& [k, v] : doc.attrs)
    if (k != "BTCPP_format" && k != "main_tree_to_execute")
      throw InputError(where(doc), "unknown attribute " + k + " of <root>");
  const XmlElement& main = pick_main(doc);
  tree_.id = *main.attr("ID");
  expanding_.emplace_back(tree_.id, main.line);
  tree_.root = build(main.children.front(), Entries{}, "");
  return as_written ? tree_.compacted() : unwrap_request_features(tree_.compacted());
}

}  // namespace

BehaviorTree from_btcpp_xml(std::string_view text, const std::string& file, bool as_written) {
  return Importer(file).run(text, as_written);
}

namespace {

/// A skill binding's name split: "place(object=cube,bin=bin_a)" -> "place"
/// and its role=value items sorted; nullopt for a plain action's name.
std::optional<std::pair<std::string, std::vector<std::string>>> split_binding(
    const std::string& name) {
  const auto open = name.find('(');
  if (open == std::string::npos || name.back() != ')') return std::nullopt;
  std::vector<std::string> items;
  std::string rest = name.substr(open + 1, name.size() - open - 2);
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    items.push_back(rest.substr(0, comma));
    rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
  }
  std::sort(items.begin(), items.end());
  return std::make_pair(name.substr(0, open), items);
}

}  // namespace

void bind_names(BehaviorTree& tree, const std::vector<std::string>& feature_names,
                const std::vector<std::string>& action_names, const std::string& file) {
  auto from = [&](const BtNode& n) { return n.origin.empty() ? "" : " (" + n.origin + ")"; };
  auto at = [&](const BtNode& n) { return SourceLocation{file, n.read_at.line, n.read_at.column}; };
  for (BtNode& n : tree.nodes) {
    if (n.kind == NodeKind::RangeCondition) {
      auto it = std::find(feature_names.begin(), feature_names.end(), n.feature);
      if (it == feature_names.end())
        throw InputError(at(n), "the tree uses feature '" + n.feature + "'" + from(n) +
                                    ", which the pipeline does not declare");
      n.condition.feature = static_cast<int>(it - feature_names.begin());
    } else if (n.kind == NodeKind::Action) {
      auto it = std::find(action_names.begin(), action_names.end(), n.action_name);
      // A skill's binding by its roles' names, in any order: BT.CPP keeps a
      // node's ports in a hash map and WriteTreeToXML writes them sorted,
      // place(bin=bin_a,object=cube) for the pipeline's
      // place(object=cube,bin=bin_a).
      if (it == action_names.end())
        if (const auto wanted = split_binding(n.action_name))
          it = std::find_if(action_names.begin(), action_names.end(),
                            [&](const std::string& a) { return split_binding(a) == wanted; });
      if (it == action_names.end())
        throw InputError(at(n), "the tree uses action '" + n.action_name + "'" + from(n) +
                                    ", which the pipeline does not declare");
      n.action = static_cast<int>(it - action_names.begin());
      n.action_name = *it;
    }
  }
}

}  // namespace ilbert
