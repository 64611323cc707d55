// Demo source plugins yield demonstration recordings (the brief's on-disk
// format): recorded folders, synthetic demonstrators, ...
#pragma once

#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "ilbert/plugin.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/progress.hpp"

namespace ilbert {

struct DemoRequest {
  std::filesystem::path out_dir;  // where to write (synthetic) or ignored (on-disk)
  int participants = 1;
  int demos_per_participant = 3;
  std::uint64_t seed = 0;
  std::string profile;  // a named participant profile; empty = the source's default
  /// Only these actions, in order (extra demonstrations for growing a tree,
  /// paper §3.3.3). Empty = the whole task.
  std::vector<std::string> actions;
  /// The world state to start from, as entity poses (extra demonstrations
  /// start where the robot is stuck). Empty = drawn like any demonstration.
  std::vector<std::string> start_entities;
  std::vector<Pose> start_poses;
};

class DemoSource : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::DemoSource;
  /// The recording folders produced, in order. Same request and seed, same
  /// bytes. Throws InputError on a bad request (unknown profile ...).
  virtual std::vector<std::filesystem::path> produce(const DemoRequest& request,
                                                     Progress& progress) = 0;
};

/// Extra demonstrations for growing a tree (paper §3.3.3), from the state the
/// robot is stuck in (`now`): the first starts exactly there; with `vary`, the
/// others start from a scene set up anew as for the first demonstrations, with
/// only the `keep` entities left where they are (the situation that calls for
/// the shown actions, e.g. the lid on the can). Alg. 1 needs the rest to vary:
/// from one identical start every condition of a new action would pin every
/// entity where it happened to be, and a later run from another start fails on
/// them. Without `vary` all start where the robot is stuck. `request` gives
/// the actions, the count (demos_per_participant), seed, profile and folder.
std::vector<std::filesystem::path> demonstrate_from(DemoSource& source, DemoRequest request,
                                                    const PoseFrame& now, bool vary,
                                                    const std::set<std::string>& keep,
                                                    Progress& progress);

}  // namespace ilbert
