// Demo source plugins yield demonstration recordings (the brief's on-disk
// format): recorded folders, synthetic demonstrators, ...
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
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

/// A take recorded live between a Start and a Stop (a camera filming the
/// person; the web page's Demonstrate). The frames are captured on the
/// source's own thread from the moment start_take returns; every method may
/// be called from any thread.
class LiveTake {
 public:
  /// A take destroyed before finish() stops capturing; its folder stays as
  /// it is (the caller removes it).
  virtual ~LiveTake() = default;

  struct Status {
    int frames = 0;      // captured so far
    double seconds = 0;  // since the first frame, at the source's rate
    bool ended = false;  // the source ended (or max_frames): finish() still writes it
    std::string error;   // the camera failed: one line; finish() throws it
  };
  virtual Status status() const = 0;
  /// The latest colour frame as a JPEG at most `max_width` pixels wide (a
  /// preview, not the recording); empty before the first frame.
  virtual std::string preview_jpeg(int max_width) const = 0;
  /// Ends the take and writes the recording; returns its folder. Returns
  /// within a few seconds even if the camera hangs. Throws InputError with
  /// one line when the take holds no usable recording (no frame, the camera
  /// failed, labels that do not fit).
  virtual std::filesystem::path finish() = 0;
};

class DemoSource : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::DemoSource;
  /// The recording folders produced, in order. Same request and seed, same
  /// bytes. Throws InputError on a bad request (unknown profile ...).
  virtual std::vector<std::filesystem::path> produce(const DemoRequest& request,
                                                     Progress& progress) = 0;
  /// A source that films (a camera) starts one take into `request.out_dir`
  /// that runs until LiveTake::finish(); throws InputError (one line) when
  /// it cannot start (no camera). The default, null, is a source without
  /// live takes: produce() makes its demonstrations.
  virtual std::unique_ptr<LiveTake> start_take(const DemoRequest& request) {
    (void)request;
    return nullptr;
  }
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
