// Ticking one learned tree in both runtimes on the same feature sequence:
// ilbert's TreeExecutor and BehaviorTree.CPP 4 with ilbert_btcpp's nodes, the
// actions scripted the same way in both (each runs a fixed number of ticks).
#pragma once

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ilbert/session.hpp"
#include "support/test_util.hpp"

namespace ilbert::test {

/// pipelines/*.yaml of the source tree, sorted: a new pipeline is picked up.
std::vector<std::filesystem::path> shipped_pipelines();

/// The pipeline's demonstrations learned into a model, or nullopt when its
/// demo source renders frames (minutes): that model comes from the rgbd_run
/// test's output instead (rgbd_model()).
std::optional<LearnedModel> learn_for_btcpp(Session& session, const std::filesystem::path& dir);
std::string why_skipped(const Session& session);
/// The model the rgbd_run test left in the build tree (ctest fixture).
std::filesystem::path rgbd_model();

std::string exported_xml(const LearnedModel& model);

/// The feature vectors the simulator showed the tree, tick by tick, in
/// `scenario` from start state `seed`.
std::vector<std::vector<double>> recorded_features(Session& session, const LearnedModel& model,
                                                   const std::string& scenario, std::uint64_t seed);

struct Trace {
  std::vector<std::string> status;  // the root's, per tick
  std::vector<std::string> events;  // "TICK start|halt ACTION", in order
  bool rejected = false;            // the runtime threw at the last tick (an invalid tree)
  /// BT.CPP's side: the `motion` port values its action nodes read at start.
  std::set<std::string> motions;
};

/// How many ticks action `index` runs before it returns SUCCESS (both runtimes).
int scripted_ticks(int index);

/// `xml` loaded into BT.CPP (ilbert_btcpp's nodes and placeholder actions
/// registered) and written back by Tree::WriteTreeToXML; with `metadata`, as
/// for Groot2 (_uid, _fullpath and the built-in models).
std::string written_by_btcpp(const LearnedModel& model, const std::string& xml, bool metadata);

/// `tick_hz` is the rate ilbert's executor counts a Timeout's time in; BT.CPP
/// ticks at that rate in real time when `tick_hz` > 0 (its Timeout has a
/// timer thread), else as fast as it can. A halt BT.CPP's timer makes between
/// two ticks is counted at the next one: where ilbert's runtime makes it.
Trace tick_ilbert(const LearnedModel& model, const std::vector<std::vector<double>>& sequence,
                  double tick_hz = 30.0);
Trace tick_btcpp(const LearnedModel& model, const std::string& xml,
                 const std::vector<std::vector<double>>& sequence, double tick_hz = 0.0);

/// The model with its tree read from `xml` (from_btcpp_xml, names bound).
LearnedModel with_tree(const LearnedModel& model, const std::string& xml);

}  // namespace ilbert::test
