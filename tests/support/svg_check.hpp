// Measures a tree drawing (to_svg): its boxes, labels and edges as drawn.
#pragma once

#include <string>
#include <vector>

namespace ilbert::test {

struct TreeDrawing {
  double width = 0, height = 0;
  int boxes = 0, edges = 0;
  /// Two boxes that overlap, a label wider than its box (at the font's
  /// widest character), an edge through a box it does not join; empty if none.
  std::vector<std::string> problems;
  double aspect() const { return height > 0 ? width / height : 0; }
};

TreeDrawing measure_tree_svg(const std::string& svg);

}  // namespace ilbert::test
