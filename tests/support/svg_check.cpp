// Reads back what to_svg drew: every <rect>/<ellipse> a node's box, the
// <text> after it its label, every <polyline> an edge.
#include "support/svg_check.hpp"

#include <algorithm>
#include <regex>

namespace ilbert::test {

namespace {

struct Box {
  double x0, y0, x1, y1;
  bool overlaps(const Box& o, double slack) const {
    return x0 + slack < o.x1 && o.x0 + slack < x1 && y0 + slack < o.y1 && o.y0 + slack < y1;
  }
  bool holds(double x, double y, double slack) const {
    return x >= x0 - slack && x <= x1 + slack && y >= y0 - slack && y <= y1 + slack;
  }
};

double attr(const std::string& tag, const std::string& name) {
  const std::regex r(" " + name + "=\"([-0-9.]+)\"");
  std::smatch m;
  if (!std::regex_search(tag, m, r)) return 0;
  return std::stod(m[1]);
}

std::string unescape(std::string s) {
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&amp;", "&"}})
    for (std::size_t at; (at = s.find(from)) != std::string::npos;) s.replace(at, from.size(), to);
  return s;
}

/// Whether the segment (ax, ay)-(bx, by), axis-parallel, crosses the inside of `b`.
bool crosses(double ax, double ay, double bx, double by, const Box& b) {
  const Box inner{b.x0 + 1, b.y0 + 1, b.x1 - 1, b.y1 - 1};
  const Box seg{std::min(ax, bx), std::min(ay, by), std::max(ax, bx), std::max(ay, by)};
  return seg.x0 <= inner.x1 && inner.x0 <= seg.x1 && seg.y0 <= inner.y1 && inner.y0 <= seg.y1;
}

}  // namespace

TreeDrawing measure_tree_svg(const std::string& svg) {
  TreeDrawing d;
  const std::size_t head = svg.find("<svg ");
  if (head == std::string::npos) {
    d.problems.push_back("no <svg> element");
    return d;
  }
  const std::string svg_tag = svg.substr(head, svg.find('>', head) - head);
  d.width = attr(svg_tag, "width");
  d.height = attr(svg_tag, "height");
  std::vector<Box> boxes;
  std::vector<std::string> labels;
  const std::regex element("<(rect|ellipse|text|polyline)([^>]*)>([^<]*)");
  std::vector<std::vector<std::pair<double, double>>> edges;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), element);
       it != std::sregex_iterator(); ++it) {
    const std::string kind = (*it)[1], tag = (*it)[2];
    if (kind == "rect") {
      const double x = attr(tag, "x"), y = attr(tag, "y");
      boxes.push_back({x, y, x + attr(tag, "width"), y + attr(tag, "height")});
    } else if (kind == "ellipse") {
      const double cx = attr(tag, "cx"), cy = attr(tag, "cy"), rx = attr(tag, "rx"),
                   ry = attr(tag, "ry");
      boxes.push_back({cx - rx, cy - ry, cx + rx, cy + ry});
    } else if (kind == "text") {
      const std::string label = unescape((*it)[3]);
      labels.push_back(label);
      if (boxes.size() != labels.size()) {
        d.problems.push_back("label '" + label + "' without its own box");
        continue;
      }
      // Helvetica's digits are 0.556 em (6.1 px at 11 px), wider than most
      // of its lower-case letters: a label of digits, names and brackets fits
      // in its length times that.
      const double half = 6.1 * static_cast<double>(label.size()) / 2;
      const double x = attr(tag, "x"), y = attr(tag, "y");
      if (!boxes.back().holds(x - half, y, 0.5) || !boxes.back().holds(x + half, y, 0.5))
        d.problems.push_back("label '" + label + "' wider than its box");
    } else {
      const std::regex point("([-0-9.]+),([-0-9.]+)");
      const std::size_t at = tag.find("points=\"");
      const std::string pts = tag.substr(at + 8);
      std::vector<std::pair<double, double>> e;
      for (auto p = std::sregex_iterator(pts.begin(), pts.end(), point);
           p != std::sregex_iterator(); ++p)
        e.emplace_back(std::stod((*p)[1]), std::stod((*p)[2]));
      edges.push_back(e);
    }
  }
  d.boxes = static_cast<int>(boxes.size());
  d.edges = static_cast<int>(edges.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    if (b.x0 < 0 || b.y0 < 0 || b.x1 > d.width || b.y1 > d.height)
      d.problems.push_back("box of '" + (i < labels.size() ? labels[i] : "?") +
                           "' outside the picture");
    for (std::size_t j = i + 1; j < boxes.size(); ++j)
      if (b.overlaps(boxes[j], 0.5))
        d.problems.push_back("boxes of '" + (i < labels.size() ? labels[i] : "?") + "' and '" +
                             (j < labels.size() ? labels[j] : "?") + "' overlap");
  }
  for (const auto& e : edges) {
    if (e.size() < 2) {
      d.problems.push_back("an edge of fewer than two points");
      continue;
    }
    for (std::size_t k = 0; k < boxes.size(); ++k) {
      const Box& b = boxes[k];
      if (b.holds(e.front().first, e.front().second, 1) ||
          b.holds(e.back().first, e.back().second, 1))
        continue;  // the boxes it joins
      for (std::size_t s = 0; s + 1 < e.size(); ++s)
        if (crosses(e[s].first, e[s].second, e[s + 1].first, e[s + 1].second, b)) {
          d.problems.push_back("an edge runs through the box of '" +
                               (k < labels.size() ? labels[k] : "?") + "'");
          break;
        }
    }
  }
  return d;
}

}  // namespace ilbert::test
