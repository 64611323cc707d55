// Extractor for recordings that already hold entity pose tracks (poses.csv):
// motion-capture exports, the synthetic demonstrator, or a previous
// `ilbert extract`. Selects and orders the pipeline's entities.
#include "ilbert/extractor.hpp"
#include "ilbert/params.hpp"

namespace {

struct Settings {
  bool allow_missing_entities = false;
};

const ilbert::Params<Settings>& settings_params() {
  // clang-format off
  static const auto p = ilbert::Params<Settings>("pose_track_import params")
      .add("allow_missing_entities", &Settings::allow_missing_entities, "Accept recordings that lack some pipeline entities (their poses stay missing) instead of failing.");
  // clang-format on
  return p;
}

class PoseTrackImport : public ilbert::Extractor {
 public:
  void configure(const YAML::Node& params, const ilbert::PluginContext& context) override {
    settings_ = settings_params().read(params, context.where);
  }

  ilbert::PoseTrack extract(const ilbert::Recording& recording,
                            const std::vector<std::string>& entities,
                            ilbert::Progress& progress) override {
    const ilbert::SourceLocation where{(recording.dir / "poses.csv").string()};
    if (!recording.poses)
      throw ilbert::InputError(where, "recording has no poses.csv (pose_track_import needs one)");
    const ilbert::PoseTrack& in = *recording.poses;
    ilbert::PoseTrack out = ilbert::PoseTrack::missing(entities, in.frames(), in.fps);
    for (size_t e = 0; e < entities.size(); ++e) {
      const int src = in.entity_index(entities[e]);
      if (src < 0) {
        if (settings_.allow_missing_entities) continue;  // stays NaN: missing, not zero
        throw ilbert::InputError(
            where, "entity '" + entities[e] + "' of the pipeline is not in the recording");
      }
      out.data.middleCols(7 * static_cast<int>(e), 7) = in.data.middleCols(7 * src, 7);
    }
    progress.update("frames", in.frames(), in.frames());
    return out;
  }

 private:
  Settings settings_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(PoseTrackImport, "pose_track_import", "1.0.0", settings_params())
