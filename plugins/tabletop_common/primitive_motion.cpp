// The primitive motion model (motion_model.hpp): a careful demonstrator's
// hand, performing what the robot's primitives do.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "tabletop_common/motion_model.hpp"
#include "tabletop_common/primitives.hpp"

namespace ilbert::tabletop {

namespace {

/// Minimum-jerk progress (Flash & Hogan): 10 t^3 - 15 t^4 + 6 t^5.
double min_jerk(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

// The careful motion model: the hand does what the robot's primitives do
// (minimum-jerk straight or arced paths, one axis at a time when robot-like),
// with the profile's precision, tremor and speed.
class PrimitiveMotion : public HandMotion {
 public:
  PrimitiveMotion(Scene& scene, const Profile& profile, Rng& rng, double fps,
                  const Eigen::Vector3d& wrist_offset, double speed_factor,
                  const std::vector<std::pair<Landmark, int>>& recorded)
      : scene_(scene),
        profile_(profile),
        rng_(rng),
        dt_(1.0 / fps),
        wrist_offset_(wrist_offset),
        speed_factor_(speed_factor),
        recorded_(recorded),
        wobble_phase_(rng.uniform(0.0, 2.0 * std::numbers::pi)) {}

  int frames() const override { return static_cast<int>(frames_.size()); }
  const std::vector<std::vector<Eigen::Vector3d>>& recorded_frames() const override {
    return frames_;
  }
  Eigen::Vector3d tcp() const override { return tcp_; }

  void begin(const Eigen::Vector3d& tcp, int next_grasp) override {
    tcp_ = tcp;
    aperture_ = open_aperture(next_grasp);
    scene_.set_tcp(tcp_);
    scene_.set_gap(gap_of(aperture_));
  }

  /// The open hand's thumb-index distance now, given the next object to grasp.
  double open_aperture(int next_grasp) const {
    if (profile_.grasp_style == "marginal" && next_grasp >= 0)
      return held_aperture(next_grasp) + profile_.marginal_margin;
    return profile_.open_width + profile_.aperture_wobble *
                                     std::sin(2.0 * std::numbers::pi * time_ / 1.7 + wobble_phase_);
  }
  double held_aperture(int object) const {
    return scene_.model().objects()[object].grasp_width + 2.0 * profile_.fingertip_pad;
  }

  void still(double seconds, int next_grasp) override {
    const int n = static_cast<int>(std::lround(seconds / dt_));
    const Eigen::Vector3d centre = tcp_;
    for (int k = 0; k < n; ++k) {
      if (scene_.held() < 0) aperture_ = open_aperture(next_grasp);
      emit(centre + rng_.normal3(profile_.tremor));
    }
    tcp_ = centre;
  }

  /// A reach or transport to `goal` along the action's path (arc), as this
  /// participant moves.
  void move(const Reach& reach) override {
    const Eigen::Vector3d& goal = reach.goal;
    const double arc = reach.arc;
    const int next_grasp = reach.next_grasp;
    const Eigen::Vector3d from = tcp_;
    if (profile_.trajectory == "right_angle") {
      // One axis at a time; up first when going up, down last when going down.
      std::vector<int> order =
          goal.z() > from.z() ? std::vector<int>{2, 0, 1} : std::vector<int>{0, 1, 2};
      Eigen::Vector3d at = from;
      for (int axis : order) {
        Eigen::Vector3d next = at;
        next[axis] = goal[axis];
        if ((next - at).norm() > 1e-3) segment(at, next, 0.0, Eigen::Vector3d::Zero(), next_grasp);
        at = next;
      }
      return;
    }
    const double bulge = arc + (profile_.trajectory == "arc" ? profile_.arc_height : 0.0);
    // A sideways deviation at mid-path, perpendicular to the chord.
    Eigen::Vector3d deviation = rng_.normal3(profile_.path_deviation);
    const Eigen::Vector3d chord = goal - from;
    if (chord.norm() > 1e-6) deviation -= deviation.dot(chord.normalized()) * chord.normalized();
    segment(from, goal, bulge, deviation, next_grasp);
  }

  /// Within 2 cm of the robot's grasp point: a grasp just closes.
  bool ready_to_grasp(int, const Eigen::Vector3d& goal) const override {
    return (goal - scene_.tcp()).norm() <= 0.02;
  }

  /// Closes the pinch on `object` (grasp) over close_duration.
  bool close_on(int object) override {
    const double from = aperture_, to = held_aperture(object);
    const int n = std::max(1, static_cast<int>(std::lround(profile_.close_duration / dt_)));
    const Eigen::Vector3d centre = tcp_;
    for (int k = 1; k <= n; ++k) {
      aperture_ = from + (to - from) * min_jerk(static_cast<double>(k) / n);
      scene_.set_gap(gap_of(aperture_));
      scene_.try_hold(object);
      emit(centre + rng_.normal3(profile_.tremor));
    }
    tcp_ = centre;
    return scene_.held() == object;
  }

  /// Opens the pinch (release) and watches the object land.
  void open_up(int next_grasp) override {
    const double from = aperture_;
    const int n = std::max(1, static_cast<int>(std::lround(profile_.open_duration / dt_)));
    const Eigen::Vector3d centre = tcp_;
    for (int k = 1; k <= n; ++k) {
      const double to = open_aperture(next_grasp);
      aperture_ = from + (to - from) * min_jerk(static_cast<double>(k) / n);
      scene_.set_gap(gap_of(aperture_));
      emit(centre + rng_.normal3(profile_.tremor));
    }
    // Until what was let go lies still (at most 3 s: something to land on).
    for (int k = 0; k < static_cast<int>(3.0 / dt_) && scene_.any_falling(); ++k) {
      aperture_ = open_aperture(next_grasp);
      emit(centre + rng_.normal3(profile_.tremor));
    }
    tcp_ = centre;
  }

  double duration_for(double length) {
    const double speed = profile_.speed * speed_factor_ *
                         std::max(0.3, 1.0 + rng_.normal(0.0, profile_.speed_variation));
    return std::max(profile_.min_duration, length / speed);
  }

 private:
  double gap_of(double aperture) const { return aperture - 2.0 * profile_.fingertip_pad; }

  void segment(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double arc,
               const Eigen::Vector3d& deviation, int next_grasp) {
    const double seconds = duration_for(path_length(from, to, arc));
    const int n = std::max(1, static_cast<int>(std::lround(seconds / dt_)));
    for (int k = 1; k <= n; ++k) {
      const double s = min_jerk(static_cast<double>(k) / n);
      if (scene_.held() < 0) aperture_ = open_aperture(next_grasp);
      emit(path_point(from, to, arc, s) + deviation * std::sin(std::numbers::pi * s));
    }
    tcp_ = to;
  }

  void emit(const Eigen::Vector3d& tcp) {
    scene_.set_tcp(tcp);
    scene_.step(dt_);
    time_ += dt_;
    frames_.push_back(recorded_row(scene_, recorded_, tcp, tcp + wrist_offset_,
                                   scene_.model().gripper().finger_axis, aperture_));
  }

  Scene& scene_;
  const Profile& profile_;
  Rng& rng_;
  double dt_;
  Eigen::Vector3d wrist_offset_;
  double speed_factor_;
  std::vector<std::pair<Landmark, int>> recorded_;
  double wobble_phase_;
  Eigen::Vector3d tcp_ = Eigen::Vector3d::Zero();
  double aperture_ = 0.0;
  double time_ = 0.0;
  std::vector<std::vector<Eigen::Vector3d>> frames_;
};

}  // namespace

std::unique_ptr<HandMotion> make_primitive_motion(Scene& scene, const Profile& profile, Rng& rng,
                                                  double fps, const Eigen::Vector3d& wrist_offset,
                                                  double speed_factor,
                                                  const RecordedColumns& recorded) {
  return std::make_unique<PrimitiveMotion>(scene, profile, rng, fps, wrist_offset, speed_factor,
                                           recorded);
}

}  // namespace ilbert::tabletop
