// Extractor plugins turn a recording into a PoseTrack: one pose per entity per
// frame (missing = NaN position, never zero).
#pragma once

#include "ilbert/plugin.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/progress.hpp"
#include "ilbert/recording.hpp"

namespace ilbert {

class Extractor : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::Extractor;
  /// Poses of `entities` (the pipeline's, in that order) for every frame of
  /// the recording. Throws InputError if the recording lacks what this
  /// extractor needs.
  virtual PoseTrack extract(const Recording& recording, const std::vector<std::string>& entities,
                            Progress& progress) = 0;
};

}  // namespace ilbert
