// aruco_rgbd: the extractor for RGB-D recordings (paper §3.1). Objects and
// glove/fingertip markers from ArUco with depth correction and a tracker
// fallback, hand landmarks also from an imported per-frame landmark file,
// then a moving average. The algorithms are in aruco_rgbd_core.
#include <spdlog/spdlog.h>

#include <optional>

#include "aruco_rgbd/recording_frames.hpp"
#include "ilbert/extractor.hpp"

namespace {

using namespace ilbert;

struct Settings {
  std::string dictionary = rgbd::kDefaultDictionary;
  ParamNode markers;
  rgbd::ExtractorSettings extractor;
  int smooth = 5;
  std::string landmarks_file = "hand_landmarks.csv";
  std::map<std::string, std::string> landmark_names{
      {"WRIST", "hand.wrist"}, {"THUMB_TIP", "hand.thumb"}, {"INDEX_FINGER_TIP", "hand.index"}};
};

// The marker params shared with synthetic_rgbd, then this extractor's own.
const Params<Settings>& settings_params() {
  // clang-format off
  static const auto p = [] { Params<Settings> p("aruco_rgbd params", "Entity positions from RGB-D frames: ArUco markers lifted to 3D with the aligned depth, a tracker while a marker is not detected, a moving average (paper §3.1). See docs/recording.md."); rgbd::add_marker_params(p, &Settings::dictionary, &Settings::markers); using X = rgbd::ExtractorSettings; p.choice("tracker", &Settings::extractor, &X::tracker, {{"kcf", "kcf"}, {"csrt", "csrt"}, {"mil", "mil"}, {"medianflow", "medianflow"}, {"none", "none"}}, "OpenCV tracker predicting a marker's image position while it is not detected, re-initialised at every detection: kcf, csrt, mil, medianflow (keypoint-based, like the paper's CMT) or none.") .add("tracker_max_frames", &Settings::extractor, &X::tracker_max_frames, "Longest run of frames the tracker alone may bridge; beyond it the entity is missing.") .min(0) .add("smooth", &Settings::smooth, "Moving average window over the positions, frames (paper §3.1: 5). 1 = off.") .min(1) .add("depth_correction", &Settings::extractor, &X::depth_correction, "Lift each marker centre to 3D with the aligned depth (else the PnP estimate from the marker's corners).") .add("depth_window", &Settings::extractor, &X::depth_window, "Side of the square around the centre whose median valid depth is used, pixels.") .min(1) .max(15) .add("depth_tolerance", &Settings::extractor, &X::depth_tolerance, "Depth further than this from the PnP estimate is not the marker's surface (occlusion, hole): PnP is kept, metres. A tracked position reads only depth within this of the last one (else missing).") .above(0) .add("roi_search", &Settings::extractor, &X::roi_search, "Detect a marker seen in the previous frame only in a region around it; the whole frame is searched only while a marker is lost. false = whole frame at full resolution every frame.") .add("roi_margin", &Settings::extractor, &X::roi_margin, "Region = the marker's box grown by this many marker sizes on each side, plus its last motion.") .min(0) .add("roi_marker_px", &Settings::extractor, &X::roi_marker_px, "A region is downscaled so its marker is about this many pixels wide (corners are refined at full resolution).") .min(16) .add("search_scale", &Settings::extractor, &X::search_scale, "Resolution of the whole-frame search for lost markers (every tenth at full resolution).") .above(0) .max(1) .choice("orientation", &Settings::extractor, &X::measure_orientation, {{"marker", true}, {"world", false}}, "Entity orientation written to the pose track: 'marker' = from each detected marker's pose (IPPE; a marker lies in its entity's x-y plane facing +z), kept while the tracker bridges; world fixtures keep the world's; 'world' = the world file's fixed orientation.") .add("turn_offset", &Settings::extractor, &X::turn_offset, "Turn the marker offset by the measured orientation (objects that turn). Off: the world's fixed orientation, robust against the tilt noise of small or blurred markers.") .add("full_search_interval", &Settings::extractor, &X::full_search_interval, "While a marker is lost, search the whole frame every this many frames.") .min(1) .group("landmarks", "Hand landmarks from a per-frame landmark file in the recording (frame,landmark,x,y,z in camera coordinates, metres: a MediaPipe hand export lifted with depth). They fill entities no marker gave in a frame.") .add("landmarks.file", &Settings::landmarks_file, "File name in the recording folder; used when present.") .format("file-name") .add("landmarks.names", &Settings::landmark_names, "Landmark name in the file -> pipeline entity."); return p; }();
  // clang-format on
  return p;
}

class ArucoRgbd : public Extractor {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    const Settings s = settings_params().read(params, context.where);
    where_ = context.where;
    if (context.pipeline && !context.pipeline->world.empty())
      world_ = World::load(context.pipeline->world);
    options_.markers =
        rgbd::read_marker_set(s.dictionary, *s.markers, where_, world_ ? &*world_ : nullptr);
    if (options_.markers.markers.empty())
      throw InputError(where_, "aruco_rgbd: params.markers names no marker (entity: {id, size})");
    if (context.pipeline)
      for (const auto& m : options_.markers.markers)
        if (context.pipeline->entity_index(m.entity) < 0)
          throw InputError(
              where_, "aruco_rgbd: marker of '" + m.entity + "', not an entity of the pipeline");
    options_.settings = s.extractor;
    options_.smooth = s.smooth;
    options_.landmarks_file = s.landmarks_file;
    options_.landmark_names = s.landmark_names;
  }

  PoseTrack extract(const Recording& recording, const std::vector<std::string>& entities,
                    Progress& progress) override {
    rgbd::ExtractionResult r = rgbd::extract_recording(recording, entities, options_,
                                                       world_ ? &*world_ : nullptr, progress);
    for (const auto& c : r.coverage)
      if (c.missing > 0)
        spdlog::info(
            "{}: {} has a position in {:.1f}% of the frames ({} marker, {} tracker, {} "
            "landmark file, {} missing)",
            recording.dir.string(), c.entity, 100.0 * c.share(), c.marker, c.tracker, c.landmarks,
            c.missing);
    return std::move(r.track);
  }

 private:
  SourceLocation where_;
  std::optional<World> world_;
  rgbd::ExtractionOptions options_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(ArucoRgbd, "aruco_rgbd", "1.0.0", settings_params())
