// The trash pipeline's session, shared by the tests that learn and run it.
#pragma once

#include <filesystem>

#include "ilbert/session.hpp"
#include "support/test_util.hpp"

namespace ilbert::test {

/// pipelines/trash_disposal.yaml with the learner settings it shipped with
/// before the learner's defaults replaced them (`goal_order:
/// last_action_first`, `pre_features: all`, `consistent_min_tau: 1`),
/// written once per test process. The dialogue cases built on the trees
/// those settings give (a livelock, a propagated widening, an answer taken
/// back) keep them.
std::filesystem::path trash_pipeline_earlier_learner();

struct TrashSession {
  std::unique_ptr<PluginRegistry> registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session;

  TrashSession() : TrashSession(source_dir() / "pipelines/trash_disposal.yaml") {}
  explicit TrashSession(const std::filesystem::path& pipeline)
      : session{load_pipeline(pipeline, registry.get()), *registry, quiet} {}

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
