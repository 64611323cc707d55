// Pictures of a tree: Graphviz DOT text and a self-laid-out SVG (tidy tree:
// every subtree gets a horizontal slot as wide as its widest level, children
// side by side, parents centred over their children).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "ilbert/bt_export.hpp"

namespace ilbert {

namespace {

std::string short_number(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string label_of(const BtNode& n, const std::vector<std::string>& features,
                     const std::vector<std::string>& actions) {
  switch (n.kind) {
    case NodeKind::Sequence:
      return n.name.empty() ? "->" : "-> " + n.name;
    case NodeKind::Fallback:
      return n.name.empty() ? "?" : "? " + n.name;
    case NodeKind::ReactiveSequence:
      return n.name.empty() ? "R->" : "R-> " + n.name;
    case NodeKind::ReactiveFallback:
      return n.name.empty() ? "R?" : "R? " + n.name;
    case NodeKind::Inverter:
      return "!";
    case NodeKind::ForceSuccess:
      return "ForceSuccess";
    case NodeKind::ForceFailure:
      return "ForceFailure";
    case NodeKind::RetryUntilSuccessful:
      return "Retry x" + std::to_string(n.param);
    case NodeKind::Repeat:
      return "Repeat x" + std::to_string(n.param);
    case NodeKind::Timeout:
      return "Timeout " + std::to_string(n.param) + " ms";
    case NodeKind::SequenceWithMemory:
      return n.name.empty() ? "->*" : "->* " + n.name;
    case NodeKind::RequestFeatures:
      return "RequestFeatures";
    case NodeKind::RangeCondition: {
      const int f = n.condition.feature;
      const std::string name = f >= 0 && f < static_cast<int>(features.size())
                                   ? features[static_cast<std::size_t>(f)]
                                   : n.feature;
      return name + " in [" + short_number(n.condition.range.lo) + ", " +
             short_number(n.condition.range.hi) + "]";
    }
    case NodeKind::Action:
      return n.action >= 0 && n.action < static_cast<int>(actions.size())
                 ? actions[static_cast<std::size_t>(n.action)]
                 : n.action_name;
  }
  return "?";
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

std::string dot_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

std::string to_dot(const BehaviorTree& tree, const std::vector<std::string>& feature_names,
                   const std::vector<std::string>& action_names) {
  tree.validate();
  std::string out = "digraph " + tree.id + " {\n  node [fontname=\"Helvetica\", fontsize=10];\n";
  for (NodeId id : tree.preorder()) {
    const BtNode& n = tree.node(id);
    std::string style;
    switch (n.kind) {
      case NodeKind::RangeCondition:
        style = "shape=ellipse";
        break;
      case NodeKind::Action:
        style = "shape=box, style=filled, fillcolor=\"#cde4ff\"";
        break;
      case NodeKind::RequestFeatures:
        style = "shape=box, style=dashed";
        break;
      default:
        style = "shape=box, style=rounded";
        break;
    }
    out += "  n" + std::to_string(id) + " [label=\"" +
           dot_escape(label_of(n, feature_names, action_names)) + "\", " + style + "];\n";
  }
  for (NodeId id : tree.preorder())
    for (NodeId c : tree.node(id).children)
      out += "  n" + std::to_string(id) + " -> n" + std::to_string(c) + ";\n";
  out += "}\n";
  return out;
}

std::string to_svg(const BehaviorTree& tree, const std::vector<std::string>& feature_names,
                   const std::vector<std::string>& action_names) {
  tree.validate();
  constexpr double kCharWidth = 6.6, kPad = 14, kHeight = 28, kLevel = 64, kGap = 12, kMargin = 20;
  const auto order = tree.preorder();
  std::vector<double> width(tree.nodes.size(), 0), slot(tree.nodes.size(), 0),
      x(tree.nodes.size(), 0), y(tree.nodes.size(), 0);
  std::vector<std::string> label(tree.nodes.size());
  for (NodeId id : order) {
    label[static_cast<std::size_t>(id)] = label_of(tree.node(id), feature_names, action_names);
    width[static_cast<std::size_t>(id)] = std::max(
        40.0, kCharWidth * static_cast<double>(label[static_cast<std::size_t>(id)].size()) + kPad);
  }
  // Slot widths bottom-up.
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const BtNode& n = tree.node(*it);
    double children = 0;
    for (NodeId c : n.children) children += slot[static_cast<std::size_t>(c)];
    if (!n.children.empty()) children += kGap * static_cast<double>(n.children.size() - 1);
    slot[static_cast<std::size_t>(*it)] = std::max(width[static_cast<std::size_t>(*it)], children);
  }
  // Positions top-down: children packed left to right, centred in the slot.
  std::vector<double> left(tree.nodes.size(), 0);
  left[static_cast<std::size_t>(tree.root)] = kMargin;
  y[static_cast<std::size_t>(tree.root)] = kMargin;
  double max_y = 0;
  for (NodeId id : order) {
    const auto i = static_cast<std::size_t>(id);
    const BtNode& n = tree.node(id);
    double children = 0;
    for (NodeId c : n.children) children += slot[static_cast<std::size_t>(c)];
    if (!n.children.empty()) children += kGap * static_cast<double>(n.children.size() - 1);
    double cursor = left[i] + 0.5 * (slot[i] - children);
    for (NodeId c : n.children) {
      left[static_cast<std::size_t>(c)] = cursor;
      y[static_cast<std::size_t>(c)] = y[i] + kLevel;
      cursor += slot[static_cast<std::size_t>(c)] + kGap;
    }
    x[i] = left[i] + 0.5 * slot[i];  // provisional centre
    max_y = std::max(max_y, y[i]);
  }
  // Parents centred over their first and last child.
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const BtNode& n = tree.node(*it);
    if (n.children.empty()) continue;
    x[static_cast<std::size_t>(*it)] = 0.5 * (x[static_cast<std::size_t>(n.children.front())] +
                                              x[static_cast<std::size_t>(n.children.back())]);
  }
  const double W = slot[static_cast<std::size_t>(tree.root)] + 2 * kMargin;
  const double H = max_y + kHeight + kMargin;
  char buf[512];
  std::string out;
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "viewBox=\"0 0 %.0f %.0f\" font-family=\"Helvetica, Arial, sans-serif\" "
                "font-size=\"11\">\n",
                W, H, W, H);
  out += buf;
  out += "<title>" + xml_escape(tree.id) + "</title>\n";
  for (NodeId id : order)
    for (NodeId c : tree.node(id).children) {
      std::snprintf(buf, sizeof buf,
                    "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#666\"/>\n",
                    x[static_cast<std::size_t>(id)], y[static_cast<std::size_t>(id)] + kHeight,
                    x[static_cast<std::size_t>(c)], y[static_cast<std::size_t>(c)]);
      out += buf;
    }
  for (NodeId id : order) {
    const auto i = static_cast<std::size_t>(id);
    const BtNode& n = tree.node(id);
    const double w = width[i];
    if (n.kind == NodeKind::RangeCondition) {
      std::snprintf(buf, sizeof buf,
                    "<ellipse cx=\"%.1f\" cy=\"%.1f\" rx=\"%.1f\" ry=\"%.1f\" fill=\"#fff7d6\" "
                    "stroke=\"#a08000\"/>\n",
                    x[i], y[i] + kHeight / 2, w / 2, kHeight / 2);
    } else {
      const char* fill = n.kind == NodeKind::Action ? "#cde4ff" : "#eeeeee";
      std::snprintf(buf, sizeof buf,
                    "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" rx=\"%d\" "
                    "fill=\"%s\" stroke=\"#444\"/>\n",
                    x[i] - w / 2, y[i], w, kHeight, n.kind == NodeKind::Action ? 0 : 6, fill);
    }
    out += buf;
    std::snprintf(
        buf, sizeof buf,
        "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\" dominant-baseline=\"middle\">", x[i],
        y[i] + kHeight / 2);
    out += buf;
    out += xml_escape(label[i]) + "</text>\n";
  }
  out += "</svg>\n";
  return out;
}

}  // namespace ilbert
