#include "support/trash_session.hpp"

#include <unistd.h>

#include <stdexcept>

namespace ilbert::test {

namespace fs = std::filesystem;

namespace {
// Removed when the test process ends.
struct OwnedFile {
  fs::path path;
  ~OwnedFile() {
    std::error_code ec;
    fs::remove(path, ec);
  }
};
}  // namespace

fs::path trash_pipeline_earlier_learner() {
  static const OwnedFile file{[] {
    std::string yaml = read_text(source_dir() / "pipelines/trash_disposal.yaml");
    const auto replace = [&](const std::string& what, const std::string& with) {
      const auto at = yaml.find(what);
      if (at == std::string::npos)
        throw std::runtime_error("trash_disposal.yaml has no '" + what + "' any more");
      yaml.replace(at, what.size(), with);
    };
    replace("world: worlds/", "world: " + (source_dir() / "pipelines/worlds").string() + "/");
    replace("  learner: {plugin: ilbert_conditions}",
            "  learner: {plugin: ilbert_conditions, params: {goal: final_state, goal_order: "
            "last_action_first, pre_features: all, relevance: paper_or_consistent, "
            "consistent_min_tau: 1}}");
    const fs::path out = fs::temp_directory_path() /
                         ("ilbert-test-trash-earlier-" + std::to_string(::getpid()) + ".yaml");
    write_text(out, yaml);
    return out;
  }()};
  return file.path;
}

}  // namespace ilbert::test
