// The trash pipeline's session, shared by the tests that learn and run it.
#pragma once

#include <filesystem>

#include "ilbert/session.hpp"
#include "support/test_util.hpp"

namespace ilbert::test {

struct TrashSession {
  std::unique_ptr<PluginRegistry> registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session{load_pipeline(source_dir() / "pipelines/trash_disposal.yaml", registry.get()),
                  *registry, quiet};

  /// Three demonstrations of one careful participant (recordings in `dir`), learned.
  LearnedModel learn(const std::filesystem::path& dir, std::uint64_t seed) {
    DemoRequest req;
    req.out_dir = dir;
    req.demos_per_participant = 3;
    req.seed = seed;
    return session.learn(session.prepare_all(session.make_demos(req)));
  }
};

}  // namespace ilbert::test
