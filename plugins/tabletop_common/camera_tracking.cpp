// Camera-like tracking (camera_tracking.hpp).
#include "tabletop_common/camera_tracking.hpp"

#include <cmath>
#include <numbers>

namespace ilbert::tabletop {

namespace {

/// A run of lost frames starts with `rate` per frame, lasting min..max frames.
std::vector<char> lost_runs(int frames, const CameraTracking& t, Rng& noise) {
  std::vector<char> lost(static_cast<std::size_t>(frames), 0);
  int run = 0;
  for (int f = 0; f < frames; ++f) {
    if (run == 0 && noise.chance(t.dropout_rate)) run = noise.integer(t.dropout_min, t.dropout_max);
    if (run > 0) {
      lost[static_cast<std::size_t>(f)] = 1;
      --run;
    }
  }
  return lost;
}

}  // namespace

PoseTrack camera_track(const std::vector<std::vector<Eigen::Vector3d>>& frames,
                       const RecordedColumns& recorded, const std::vector<std::string>& entities,
                       double fps, const CameraTracking& hand, const CameraTracking& object,
                       const HumanStyle& style, const Scene& scene, Rng& noise) {
  const int n = static_cast<int>(frames.size());
  PoseTrack track = PoseTrack::missing(entities, n, fps);
  const double dt = 1.0 / fps;
  // The hand is found or lost as a whole (one detector for its landmarks).
  std::vector<char> hand_lost = lost_runs(n, hand, noise);
  if (style.hand_lost_at_start)
    for (int f = 0; f < std::min(n, static_cast<int>(style.hand_lost_s * fps)); ++f)
      hand_lost[static_cast<std::size_t>(f)] = 1;
  std::vector<int> containers;
  for (int i = 0; i < static_cast<int>(scene.model().objects().size()); ++i) {
    const SceneObject& o = scene.model().objects()[static_cast<std::size_t>(i)];
    if (o.fixture && o.shape && o.shape->shape().hollow) containers.push_back(i);
  }
  for (std::size_t e = 0; e < recorded.size(); ++e) {
    const bool is_object = recorded[e].first == Landmark::Object;
    const CameraTracking& t = is_object ? object : hand;
    const std::vector<char> lost = is_object ? lost_runs(n, t, noise) : hand_lost;
    // Inside a container the marker is hidden: this demonstration reports
    // it at a wrong place (§4.3.2), or not.
    const bool movable =
        is_object && !scene.model().objects()[static_cast<std::size_t>(recorded[e].second)].fixture;
    const bool misdetect = noise.chance(t.occluded_misdetection) && movable;
    const double angle = noise.uniform(0.0, 2.0 * std::numbers::pi);
    const Eigen::Vector3d off = t.misdetection_offset * noise.uniform(0.5, 1.0) *
                                Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.3);
    const double rho = std::exp(-dt / t.drift_time_s);  // AR(1) bias: Ornstein-Uhlenbeck
    Eigen::Vector3d bias = noise.normal3(t.drift);
    Eigen::Vector3d last = Eigen::Vector3d::Constant(std::nan(""));
    for (int f = 0; f < n; ++f) {
      const Eigen::Vector3d truth = frames[static_cast<std::size_t>(f)][e];
      bias = rho * bias + std::sqrt(1.0 - rho * rho) * noise.normal3(t.drift);
      Eigen::Vector3d seen = truth + bias + noise.normal3(t.jitter);
      if (noise.chance(t.outlier_rate)) seen += noise.normal3(t.outlier_size);
      if (is_object && f > 0) {
        const double speed = (truth - frames[static_cast<std::size_t>(f - 1)][e]).norm() / dt;
        if (t.blur_speed > 0 && speed > t.blur_speed && noise.chance(t.blur_loss) &&
            last.allFinite())
          seen = last;  // motion blur: the tracker predicts where it was
        if (misdetect)
          for (int c : containers)
            if (scene.model().objects()[static_cast<std::size_t>(c)].shape->contains(scene.pose(c),
                                                                                     truth))
              seen = truth + off + noise.normal3(t.jitter);
      }
      Pose pose;
      if (!lost[static_cast<std::size_t>(f)]) {
        pose.position = seen;
        last = seen;
      }
      track.set_pose(f, static_cast<int>(e), pose);
    }
  }
  return track;
}

}  // namespace ilbert::tabletop
