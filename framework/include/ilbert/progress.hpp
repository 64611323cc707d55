// Progress of long work. The CLI shows a bar on a terminal and nothing when piped.
#pragma once

#include <string_view>

namespace ilbert {

class Progress {
 public:
  virtual ~Progress() = default;
  /// `done` of `total` units of `what` are finished.
  virtual void update(std::string_view what, long done, long total) = 0;
};

/// Reports nothing.
class NoProgress final : public Progress {
 public:
  void update(std::string_view, long, long) override {}
};

}  // namespace ilbert
