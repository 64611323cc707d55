// Helpers shared by the unit tests: temporary folders and running the CLI.
#pragma once

#include <filesystem>
#include <string>

#include "ilbert/behavior_tree.hpp"

namespace ilbert::test {

/// A fresh folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& tag);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
  /// CPU time (user + system) the command and its children used. "It
  /// answers fast" is checked on this, not on the wall clock: on a loaded
  /// machine a process may wait seconds for a core without doing more work.
  double cpu_seconds = 0.0;
};

/// Runs build/bin/ilbert with `args` (a shell-quoted string), optionally with
/// extra environment assignments ("ILBERT_PLUGIN_PATH=... "). Not from two
/// threads at once: cpu_seconds counts every child reaped meanwhile.
CommandResult run_cli(const std::string& args, const std::string& env = {});

/// Writes `text` to `path` (creating folders).
void write_text(const std::filesystem::path& path, const std::string& text);
/// The whole file as text ("" if it cannot be read).
std::string read_text(const std::filesystem::path& path);

/// The source tree (for shipped pipelines and fixtures).
std::filesystem::path source_dir();

/// The subtree under `id` as text: kinds, names, decorator ports, features,
/// ranges, actions (with their bound index if `action_index`).
std::string tree_shape(const BehaviorTree& t, NodeId id, bool action_index = true);

}  // namespace ilbert::test
