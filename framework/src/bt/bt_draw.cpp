// Pictures of a tree: Graphviz DOT text and a self-laid-out SVG (a layered
// tidy tree whose bushy levels wrap into indented rows, so a tree of some 50
// nodes keeps a page's proportions; docs/algorithms.md).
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

namespace {

// The drawing's measures (px): a box's height and padding, the width of a
// character of the 11 px font (an upper bound for Helvetica's), the space
// between a parent's top and its children's, between siblings and between
// wrapped rows, and the indent of wrapped rows (their trunk runs in it).
constexpr double kCharWidth = 6.6, kPad = 14, kHeight = 28, kLevel = 64, kGap = 12;
constexpr double kRowGap = 36, kIndent = 24, kMargin = 20, kBus = 16;

/// A subtree's drawing: its block's size, every node's box position relative
/// to the block, and the edges as polylines.
struct Block {
  double w = 0, h = 0;
};

struct Layout {
  const BehaviorTree& tree;
  std::vector<double> width;  // of each node's box
  std::vector<double> x, y;   // box centre x and top y, relative to the subtree's block
  std::vector<Block> block;
  std::vector<std::vector<std::pair<double, double>>> edge;  // by child: points, relative
  std::vector<NodeId> parent;

  /// Lays out `id`'s subtree in at most `max_w` (wider only where one box is).
  /// A parent's children stand in one row under it, the parent centred, if
  /// they fit; else in rows of their own, indented, reached by a trunk down
  /// the left: the tidy tree of a bushy level wraps instead of widening.
  void place(NodeId id, double max_w) {
    const auto i = static_cast<std::size_t>(id);
    const BtNode& n = tree.node(id);
    x[i] = width[i] / 2;
    y[i] = 0;
    block[i] = {width[i], kHeight};
    if (n.children.empty()) return;
    for (NodeId c : n.children) place(c, max_w - kIndent);
    double row = 0;
    for (NodeId c : n.children) row += block[static_cast<std::size_t>(c)].w;
    row += kGap * static_cast<double>(n.children.size() - 1);
    if (row <= max_w || n.children.size() == 1) {
      const double w = std::max(width[i], row);
      x[i] = w / 2;
      double cursor = (w - row) / 2, h = 0;
      for (NodeId c : n.children) {
        const auto k = static_cast<std::size_t>(c);
        shift(c, cursor, kLevel);
        edge[k] = {{x[i], kHeight}, {x[i], kLevel - kBus}, {x[k], kLevel - kBus}, {x[k], kLevel}};
        cursor += block[k].w + kGap;
        h = std::max(h, block[k].h);
      }
      block[i] = {w, kLevel + h};
      return;
    }
    // Rows filled greedily, in order, each as wide as max_w allows.
    // The parent at the left, its box over the trunk (boxes are >= 40 wide).
    const double trunk = kIndent / 2;
    x[i] = width[i] / 2;
    double top = kLevel, cursor = kIndent, row_h = 0, w = x[i] + width[i] / 2;
    for (std::size_t r = 0; r < n.children.size(); ++r) {
      const auto k = static_cast<std::size_t>(n.children[r]);
      if (cursor > kIndent && cursor + block[k].w > max_w) {
        top += row_h + kRowGap;
        cursor = kIndent;
        row_h = 0;
      }
      shift(n.children[r], cursor, top);
      edge[k] = {{trunk, kHeight}, {trunk, top - kBus}, {x[k], top - kBus}, {x[k], top}};
      cursor += block[k].w + kGap;
      row_h = std::max(row_h, block[k].h);
      w = std::max(w, cursor - kGap);
    }
    block[i] = {w, top + row_h};
  }

  /// Moves `id`'s subtree (boxes and edges) by (dx, dy).
  void shift(NodeId id, double dx, double dy) {
    const auto i = static_cast<std::size_t>(id);
    x[i] += dx;
    y[i] += dy;
    for (NodeId c : tree.node(id).children) {
      shift(c, dx, dy);
      for (auto& p : edge[static_cast<std::size_t>(c)]) p.first += dx, p.second += dy;
    }
  }
};

}  // namespace

std::string to_svg(const BehaviorTree& tree, const std::vector<std::string>& feature_names,
                   const std::vector<std::string>& action_names) {
  tree.validate();
  const auto order = tree.preorder();
  const std::size_t count = tree.nodes.size();
  std::vector<std::string> label(count);
  Layout l{tree,
           std::vector<double>(count, 0),
           std::vector<double>(count, 0),
           std::vector<double>(count, 0),
           std::vector<Block>(count),
           std::vector<std::vector<std::pair<double, double>>>(count),
           {}};
  double widest = 0;
  for (NodeId id : order) {
    const auto i = static_cast<std::size_t>(id);
    label[i] = label_of(tree.node(id), feature_names, action_names);
    l.width[i] = std::max(40.0, kCharWidth * static_cast<double>(label[i].size()) + kPad);
    widest = std::max(widest, l.width[i]);
  }
  // The width bound whose drawing comes closest to a page's 3:2, from one
  // box wide (every level wrapped) to unbounded (the plain tidy tree): the
  // same tree reads on a screen and on paper, whatever its shape.
  l.place(tree.root, 1e12);
  const double unbounded = l.block[static_cast<std::size_t>(tree.root)].w;
  double best_w = 1e12, best = 1e300;
  for (int k = 0; k <= 40; ++k) {
    const double bound = widest + kIndent + (unbounded - widest) * std::pow(k / 40.0, 2.0);
    l.place(tree.root, bound);
    const Block& b = l.block[static_cast<std::size_t>(tree.root)];
    const double off = std::abs(std::log((b.w + 2 * kMargin) / (b.h + 2 * kMargin) / 1.5));
    if (off < best - 1e-9) best = off, best_w = bound;
  }
  l.place(tree.root, best_w);
  l.shift(tree.root, kMargin, kMargin);
  const Block& b = l.block[static_cast<std::size_t>(tree.root)];
  const double W = b.w + 2 * kMargin, H = b.h + 2 * kMargin;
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
      out += "<polyline fill=\"none\" stroke=\"#666\" points=\"";
      for (const auto& [px, py] : l.edge[static_cast<std::size_t>(c)]) {
        std::snprintf(buf, sizeof buf, "%.1f,%.1f ", px, py);
        out += buf;
      }
      out.back() = '"';
      out += "/>\n";
    }
  for (NodeId id : order) {
    const auto i = static_cast<std::size_t>(id);
    const BtNode& n = tree.node(id);
    const double w = l.width[i], x = l.x[i], y = l.y[i];
    if (n.kind == NodeKind::RangeCondition) {
      std::snprintf(buf, sizeof buf,
                    "<ellipse cx=\"%.1f\" cy=\"%.1f\" rx=\"%.1f\" ry=\"%.1f\" fill=\"#fff7d6\" "
                    "stroke=\"#a08000\"/>\n",
                    x, y + kHeight / 2, w / 2, kHeight / 2);
    } else {
      const char* fill = n.kind == NodeKind::Action ? "#cde4ff" : "#eeeeee";
      std::snprintf(buf, sizeof buf,
                    "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" rx=\"%d\" "
                    "fill=\"%s\" stroke=\"#444\"/>\n",
                    x - w / 2, y, w, kHeight, n.kind == NodeKind::Action ? 0 : 6, fill);
    }
    out += buf;
    std::snprintf(
        buf, sizeof buf,
        "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\" dominant-baseline=\"middle\">", x,
        y + kHeight / 2);
    out += buf;
    out += xml_escape(label[i]) + "</text>\n";
  }
  out += "</svg>\n";
  return out;
}

}  // namespace ilbert
