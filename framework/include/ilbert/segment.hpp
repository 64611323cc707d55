// An action occurrence in a demonstration.
#pragma once

#include <string>
#include <vector>

namespace ilbert {

/// Frames [first, last] (inclusive, 0-based) show `action`.
struct Segment {
  std::string action;
  int first = 0;
  int last = 0;
  bool operator==(const Segment&) const = default;
};

using Segmentation = std::vector<Segment>;

/// The action sequence a segmentation shows (consecutive duplicates merged).
std::vector<std::string> action_sequence(const Segmentation& segments);

}  // namespace ilbert
