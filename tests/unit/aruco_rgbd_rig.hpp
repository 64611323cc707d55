// Rendered RGB-D clips with known ground truth for the aruco_rgbd tests and
// benchmark: a synthetic trash-disposal demonstration (no tracking noise:
// its poses are the truth) filmed by the overhead Kinect of
// pipelines/trash_disposal_rgbd.yaml, with that pipeline's markers.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "aruco_rgbd/marker_extractor.hpp"
#include "aruco_rgbd/renderer.hpp"
#include "ilbert/pipeline.hpp"
#include "tabletop_common/demonstrator.hpp"

namespace ilbert::test {

struct RgbdClip {
  PoseTrack truth;  // the frames' ground truth
  std::vector<cv::Mat> color, depth;
};

class RgbdRig {
 public:
  explicit RgbdRig(const std::filesystem::path& source_dir, double scale = 1.0) {
    pipeline = load_pipeline(source_dir / "pipelines/trash_disposal_rgbd.yaml", nullptr);
    world = World::load(pipeline.world);
    demos.configure_with(
        YAML::Load("{tracking: {hand_noise: 0, object_noise: 0, dropout_probability: 0}}"),
        tabletop::SceneModel::from_world(world), pipeline,
        SourceLocation{pipeline.file.string(), 1, 1});
    const StageSpec* stage = pipeline.stage("extractor");
    markers = rgbd::read_marker_set(stage->params, stage->params_where, &world);
    camera = rgbd::scaled_intrinsics(rgbd::overhead_kinect_camera(), scale);
    for (const auto& e : pipeline.entities) entities.push_back(e.name);
  }

  /// The first demonstration of a cohort drawn from `seed`.
  Recording demonstration(std::uint64_t seed) const {
    DemoRequest r;
    r.demos_per_participant = 3;
    r.seed = seed;
    const auto plan = demos.plan_cohort(r).front();
    return demos.record(plan, tabletop::SyntheticDemos::demo_seed(seed, plan));
  }

  /// `count` frames of `demo` from the first frame of `action` minus `lead`.
  /// `edit` may change the truth before it is rendered (turn an object).
  RgbdClip clip(const Recording& demo, const std::string& action, int lead, int count,
                const rgbd::RenderSettings& settings, std::uint64_t seed = 7,
                const std::function<void(PoseTrack&)>& edit = {}) const {
    int first = 0;
    for (const auto& s : *demo.labels)
      if (s.action == action) {
        first = std::max(0, s.first - lead);
        break;
      }
    count = std::min(count, demo.poses->frames() - first);
    RgbdClip clip;
    clip.truth = PoseTrack::missing(demo.poses->entities, count, demo.poses->fps);
    clip.truth.data = demo.poses->data.middleRows(first, count);
    if (edit) edit(clip.truth);
    const rgbd::RgbdRenderer renderer(world, markers, camera, settings);
    cv::RNG rng(seed);
    for (int f = 0; f < count; ++f) {
      cv::Mat c, d;
      renderer.render(rgbd::states_at(clip.truth, f), rng, c, d);
      clip.color.push_back(c);
      clip.depth.push_back(d);
    }
    return clip;
  }

  /// Runs the extractor over a clip; `sources` gets how each pose was found.
  PoseTrack extract(const RgbdClip& clip, const rgbd::ExtractorSettings& settings, int smooth,
                    std::vector<std::vector<rgbd::Source>>* sources = nullptr) const {
    rgbd::MarkerExtractor extractor(entities, markers, camera, settings, &world);
    PoseTrack track = PoseTrack::missing(entities, clip.truth.frames(), clip.truth.fps);
    for (int f = 0; f < clip.truth.frames(); ++f) {
      const rgbd::FrameResult r = extractor.process(clip.color[f], clip.depth[f]);
      for (std::size_t e = 0; e < entities.size(); ++e) {
        Pose p;
        p.position = r.positions[e];
        p.orientation = r.orientations[e];
        track.set_pose(f, static_cast<int>(e), p);
      }
      if (sources) sources->push_back(r.sources);
    }
    rgbd::smooth_positions(track, smooth);
    return track;
  }

  Pipeline pipeline;
  World world;
  tabletop::SyntheticDemos demos;
  rgbd::MarkerSet markers;
  CameraIntrinsics camera;
  std::vector<std::string> entities;
};

/// Position errors (metres) of `entity` over the frames where `track` has one.
inline std::vector<double> position_errors(const PoseTrack& track, const PoseTrack& truth,
                                           const std::string& entity) {
  std::vector<double> errors;
  const int e = track.entity_index(entity), t = truth.entity_index(entity);
  for (int f = 0; f < track.frames(); ++f) {
    const Pose p = track.pose(f, e), q = truth.pose(f, t);
    if (p.valid() && q.valid()) errors.push_back((p.position - q.position).norm());
  }
  return errors;
}

/// Orientation errors (degrees) of `entity` over the frames where `track` has a pose.
inline std::vector<double> orientation_errors(const PoseTrack& track, const PoseTrack& truth,
                                              const std::string& entity) {
  std::vector<double> errors;
  const int e = track.entity_index(entity), t = truth.entity_index(entity);
  for (int f = 0; f < track.frames(); ++f) {
    const Pose p = track.pose(f, e), q = truth.pose(f, t);
    if (p.valid() && q.valid())
      errors.push_back(Eigen::AngleAxisd(p.orientation.conjugate() * q.orientation).angle() *
                       180.0 / M_PI);
  }
  return errors;
}

inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(q * v.size())))];
}

inline double coverage(const PoseTrack& track, const std::string& entity) {
  const int e = track.entity_index(entity);
  int n = 0;
  for (int f = 0; f < track.frames(); ++f) n += track.pose(f, e).valid() ? 1 : 0;
  return track.frames() ? static_cast<double>(n) / track.frames() : 0.0;
}

}  // namespace ilbert::test
