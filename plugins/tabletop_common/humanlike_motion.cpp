// The humanlike motion model (motion_model.hpp): a person's hand, not the
// robot's primitives. It decides where the hand goes from what a move is for
// (Reach): a reach ends with the pinch on the object at a height and from a
// direction of the participant's own, a transport ends over the target at a
// release height of their own; the robot's primitive goal is only used for
// free moves. Style comes from Profile::style (drawn per participant from
// humanlike.yaml), per-demonstration variation from `rng`.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "tabletop_common/motion_model.hpp"

namespace ilbert::tabletop {

namespace {

constexpr double kPi = std::numbers::pi;

double min_jerk(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

/// A polyline through via points with its corners cut (Chaikin), walked by
/// arc length: a smooth path through the participant's via points.
class Path {
 public:
  Path(std::vector<Eigen::Vector3d> points, int smoothing) : points_(std::move(points)) {
    for (int it = 0; it < smoothing && points_.size() > 2; ++it) {
      std::vector<Eigen::Vector3d> next{points_.front()};
      for (std::size_t k = 0; k + 1 < points_.size(); ++k) {
        next.push_back(0.75 * points_[k] + 0.25 * points_[k + 1]);
        next.push_back(0.25 * points_[k] + 0.75 * points_[k + 1]);
      }
      next.push_back(points_.back());
      points_ = std::move(next);
    }
    cumulative_.push_back(0.0);
    for (std::size_t k = 1; k < points_.size(); ++k)
      cumulative_.push_back(cumulative_.back() + (points_[k] - points_[k - 1]).norm());
  }
  double length() const { return cumulative_.back(); }
  /// The point at fraction s of the length.
  Eigen::Vector3d at(double s) const {
    const double d = std::clamp(s, 0.0, 1.0) * length();
    auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), d);
    if (it == cumulative_.end()) return points_.back();
    const std::size_t k = static_cast<std::size_t>(it - cumulative_.begin());
    const double span = cumulative_[k] - cumulative_[k - 1];
    const double u = span > 0 ? (d - cumulative_[k - 1]) / span : 0.0;
    return points_[k - 1] + u * (points_[k] - points_[k - 1]);
  }

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> cumulative_;
};

Eigen::Vector3d horizontal(const Eigen::Vector3d& v) { return {v.x(), v.y(), 0.0}; }

class HumanlikeMotion : public HandMotion {
 public:
  HumanlikeMotion(Scene& scene, const Profile& profile, Rng& rng, double fps,
                  const Eigen::Vector3d& wrist_offset, const RecordedColumns& recorded)
      : scene_(scene),
        profile_(profile),
        st_(profile.style),
        rng_(rng),
        dt_(1.0 / fps),
        hand_length_(wrist_offset.norm() * st_.hand_scale),
        recorded_(recorded) {
    // This demonstration's variation of the participant's style, drawn once
    // in a fixed order (trajectory_variation, grasp_variation and
    // release_variation scale how much a participant varies, §4.2).
    speed_ = profile.speed * std::max(0.5, 1.0 + rng_.normal(0.0, profile.speed_variation));
    curvature_ =
        std::max(0.0, st_.curvature * (1.0 + rng_.normal(0.0, 0.5 * st_.trajectory_variation)));
    lift_ = std::max(0.01, st_.lift * (1.0 + rng_.normal(0.0, 0.5 * st_.trajectory_variation)));
    bulge_side_ = rng_.chance(0.5) ? 1.0 : -1.0;
    tilt_ = std::clamp(st_.approach_tilt_deg + rng_.normal(0.0, 25.0 * st_.grasp_variation), 0.0,
                       75.0) *
            kPi / 180.0;
    azimuth_offset_ = rng_.normal(0.0, 0.6 * st_.grasp_variation + 0.1);
    grasp_height_ =
        std::clamp(st_.grasp_height + rng_.normal(0.0, 0.2 * st_.grasp_variation), 0.2, 0.9);
    approach_distance_ = std::max(
        0.015, st_.approach_distance * (1.0 + rng_.normal(0.0, 0.4 * st_.trajectory_variation)));
    clearance_ = std::max(
        0.01, st_.release_clearance * (1.0 + rng_.normal(0.0, 0.5 * st_.release_variation)));
    release_dx_ = rng_.normal(0.0, st_.release_offset);
    release_dy_ = rng_.normal(0.0, st_.release_offset);
    yaw_ = rng_.normal(0.0, 0.25);
    miss_ = rng_.chance(st_.missed_grasp_rate);
    wobble_phase_ = rng_.uniform(0.0, 2.0 * kPi);
  }

  int frames() const override { return static_cast<int>(frames_.size()); }
  const std::vector<std::vector<Eigen::Vector3d>>& recorded_frames() const override {
    return frames_;
  }
  Eigen::Vector3d tcp() const override { return tcp_; }

  void begin(const Eigen::Vector3d& tcp, int next_grasp) override {
    tcp_ = tcp;
    hand_dir_ = Eigen::Vector3d::UnitZ();
    aperture_ = open_aperture(next_grasp);
    scene_.set_tcp(tcp_);
    scene_.set_gap(gap_of(aperture_));
  }

  void still(double seconds, int next_grasp) override {
    const int n = static_cast<int>(std::lround(seconds / dt_));
    for (int k = 0; k < n; ++k) {
      if (scene_.held() < 0) aperture_ = open_aperture(next_grasp);
      emit(tcp_ + rng_.normal3(profile_.tremor));
    }
  }

  /// After a reach for `object` the hand closes where it is (even beside the
  /// object: a missed grasp); otherwise it first reaches.
  bool ready_to_grasp(int object, const Eigen::Vector3d&) const override {
    return reached_ == object || scene_.between_fingers(object);
  }

  void move(const Reach& r) override {
    reached_ = -1;
    if (r.way_back) {
      // The hand left near the object after the last release, drifting.
      linger(st_.linger_s * rng_.uniform(0.6, 1.4));
    } else if (rng_.chance(st_.pause_rate)) {
      still(st_.pause_s * rng_.uniform(0.5, 1.5), r.next_grasp);  // a pause before starting
    }
    if (r.grasp >= 0 && scene_.held() < 0) {
      reach_for(r.grasp);
    } else if (r.release && scene_.held() >= 0) {
      carry_over(r.target, r.goal);
    } else {
      const Eigen::Vector3d end = r.goal + rng_.normal3(profile_.end_precision);
      main_move(via_path(tcp_, end, 0.0, false), end, r.next_grasp,
                r.way_back ? Eigen::Vector3d::UnitZ() : hand_dir_);
    }
  }

  bool close_on(int object) override {
    bool held = close_to(object, held_aperture(object));
    if (held && rng_.chance(st_.regrasp_rate)) {
      // A re-grasp: opens a little (letting go), shifts the pinch, closes again.
      change_aperture(held_aperture(object) + rng_.uniform(0.02, 0.035), 0.3);
      const Eigen::AlignedBox3d box = object_box(object);
      Eigen::Vector3d shifted =
          tcp_ + Eigen::Vector3d(rng_.normal(0.0, 0.004), rng_.normal(0.0, 0.004),
                                 rng_.uniform(-0.01, 0.01));
      shifted = shifted.cwiseMax(box.min() + Eigen::Vector3d::Constant(0.004))
                    .cwiseMin(box.max() - Eigen::Vector3d::Constant(0.004));
      straight(tcp_, shifted, 0.3);
      held = close_to(object, held_aperture(object));
    }
    if (!held) {
      change_aperture(2.0 * profile_.fingertip_pad + 0.005, 0.2);  // closed on nothing
      // Closed beside the object: the hand is not where it can grasp, so the
      // next try homes in on the object again. Else a hand that started
      // above the object (no reach to show again) closed on the same empty
      // spot twice more and carried nothing.
      reached_ = -1;
    }
    return held;
  }

  void open_up(int next_grasp) override {
    // A person releasing opens until the object is let go: an opening only a
    // little beyond the next object (marginal_opening) that is narrower than
    // the held one would keep it in the hand, and the demonstration would
    // carry it on to the next object instead of showing the task.
    const double from = aperture_;
    double to = open_aperture(next_grasp);
    if (scene_.held() >= 0)
      to = std::max(to, held_aperture(scene_.held()) +
                            2.0 * scene_.model().gripper().grip_compliance +
                            profile_.marginal_margin);
    const int n = std::max(1, static_cast<int>(std::lround(profile_.open_duration / dt_)));
    const Eigen::Vector3d centre = tcp_;
    const double rise = rng_.uniform(0.0, 0.01);  // the hand draws back a little as it opens
    for (int k = 1; k <= n; ++k) {
      const double s = min_jerk(static_cast<double>(k) / n);
      aperture_ = from + (to - from) * s;
      scene_.set_gap(gap_of(aperture_));
      tcp_ = centre + Eigen::Vector3d(0, 0, rise * s);
      emit(tcp_ + rng_.normal3(profile_.tremor));
    }
    for (int k = 0; k < static_cast<int>(3.0 / dt_) && scene_.any_falling(); ++k) still(dt_, -1);
  }

 private:
  double gap_of(double aperture) const { return aperture - 2.0 * profile_.fingertip_pad; }
  double held_aperture(int object) const {
    return scene_.model().objects()[object].grasp_width + 2.0 * profile_.fingertip_pad;
  }
  double open_aperture(int next_grasp) const {
    if (st_.marginal_opening && next_grasp >= 0)
      return held_aperture(next_grasp) + profile_.marginal_margin;
    return profile_.open_width +
           profile_.aperture_wobble * std::sin(2.0 * kPi * time_ / 1.7 + wobble_phase_);
  }
  Eigen::AlignedBox3d object_box(int object) const {
    const SceneObject& o = scene_.model().objects()[object];
    if (!o.shape) {
      const Eigen::Vector3d p = scene_.pose(object).position;
      return Eigen::AlignedBox3d(p - Eigen::Vector3d::Constant(0.01),
                                 p + Eigen::Vector3d::Constant(0.01));
    }
    return o.shape->bounds(scene_.pose(object));
  }

  /// The direction from the pinch to the wrist when the hand comes from
  /// `from` at the demonstration's tilt: behind the fingers along the approach.
  Eigen::Vector3d approach_dir(const Eigen::Vector3d& at, const Eigen::Vector3d& from) const {
    const Eigen::Vector3d h = horizontal(from - at);
    const double phi = (h.norm() > 1e-6 ? std::atan2(h.y(), h.x()) : 0.0) + azimuth_offset_;
    return {std::sin(tilt_) * std::cos(phi), std::sin(tilt_) * std::sin(phi), std::cos(tilt_)};
  }

  /// Reach for an object: a curved main movement to a pre-grasp point off the
  /// object along the approach direction, then the slower homing-in to the
  /// pinch point (where a person grasps: not the robot's grasp point).
  void reach_for(int object) {
    const Eigen::AlignedBox3d box = object_box(object);
    const Eigen::Vector3d c = box.center(), half = box.sizes() / 2.0;
    Eigen::Vector3d pinch(c.x() + rng_.normal(0.0, 0.15 * half.x()),
                          c.y() + rng_.normal(0.0, 0.15 * half.y()),
                          box.min().z() + grasp_height_ * box.sizes().z());
    pinch = pinch.cwiseMax(box.min() + Eigen::Vector3d::Constant(0.004))
                .cwiseMin(box.max() - Eigen::Vector3d::Constant(0.004));
    const Eigen::Vector3d dir = approach_dir(pinch, tcp_);
    if (miss_ && !missed_.count(object)) {
      // The first grasp closes short of the object (an undershoot beside it).
      missed_.insert(object);
      Eigen::Vector3d side = horizontal(dir);
      side = side.norm() > 1e-6 ? side.normalized() : Eigen::Vector3d::UnitX();
      const double tolerance = scene_.model().gripper().grasp_tolerance;
      pinch += side * (half.head<2>().norm() + tolerance + rng_.uniform(0.01, 0.025));
    }
    const Eigen::Vector3d pre = pinch + dir * approach_distance_;
    main_move(via_path(tcp_, pre, 0.0, false), pre, object, dir);
    // Homing in: slow, along the approach direction.
    const double home_s = std::max(0.35, approach_distance_ / (0.35 * speed_));
    straight(pre, pinch, home_s);
    reached_ = object;
  }

  /// Carry what the hand holds over `target` (an object, or -1: the robot's
  /// goal's point) and stop at the participant's release height.
  void carry_over(int target, const Eigen::Vector3d& robot_goal) {
    Eigen::Vector3d centre = robot_goal;
    double top = robot_goal.z();
    if (target >= 0) {
      const Eigen::AlignedBox3d box = object_box(target);
      centre = box.center();
      top = box.max().z();
      const double reach = 0.3 * std::min(box.sizes().x(), box.sizes().y());
      release_dx_ = std::clamp(release_dx_, -reach, reach);
      release_dy_ = std::clamp(release_dy_, -reach, reach);
    }
    const Eigen::AlignedBox3d held = object_box(scene_.held());
    const double below = tcp_.z() - held.min().z();  // held object's bottom under the pinch
    const Eigen::Vector3d end(centre.x() + release_dx_, centre.y() + release_dy_,
                              top + clearance_ + below);
    main_move(via_path(tcp_, end, lift_, true), end, -1, hand_dir_);
  }

  /// Via points of a move: natural (lifted, curved sideways, corners cut) or
  /// robot-imitating (up, across, down with rounded corners, §4.2).
  Path via_path(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double lift,
                bool carry) const {
    const double high = std::max(from.z() + lift, to.z());
    if (st_.robot_like && (to - from).norm() > 0.03) {
      const Eigen::Vector3d up(from.x(), from.y(), std::max(high, from.z()));
      const Eigen::Vector3d over(to.x(), to.y(), std::max(high, from.z()));
      return Path({from, up, over, to}, 1);
    }
    const Eigen::Vector3d chord = to - from;
    Eigen::Vector3d side = Eigen::Vector3d::UnitZ().cross(chord);
    side = side.norm() > 1e-6 ? side.normalized() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d bulge = side * (bulge_side_ * curvature_ * chord.norm());
    std::vector<Eigen::Vector3d> via{from};
    if (carry) via.push_back(from + Eigen::Vector3d(0, 0, lift) + 0.15 * chord);  // pick up first
    Eigen::Vector3d mid = from + 0.5 * chord + bulge;
    mid.z() = std::max(mid.z(), 0.5 * (from.z() + high) + 0.5 * lift);
    via.push_back(mid);
    via.push_back(to);
    return Path(via, 3);
  }

  /// The main (ballistic) part of a move along `path`, at the participant's
  /// speed with their velocity skew; maybe a hesitation part-way, maybe an
  /// overshoot past `end` and a correction back. The wrist turns from its
  /// direction now to `dir`; the hand pre-shapes for `next_grasp`.
  void main_move(const Path& path, const Eigen::Vector3d& end, int next_grasp,
                 const Eigen::Vector3d& dir) {
    const Eigen::Vector3d dir_from = hand_dir_;
    const double aperture_from = aperture_;
    const double total = std::max(profile_.min_duration, path.length() / speed_);
    const bool hesitate = rng_.chance(st_.hesitation_rate);
    const double split = hesitate ? rng_.uniform(0.3, 0.7) : 1.0;
    const bool overshoot = rng_.chance(st_.overshoot_rate);
    Eigen::Vector3d past = Eigen::Vector3d::Zero();
    if (overshoot) {
      const Eigen::Vector3d travel = path.at(1.0) - path.at(0.95);
      if (travel.norm() > 1e-6) past = travel.normalized() * st_.overshoot * rng_.uniform(0.6, 1.4);
    }
    auto part = [&](double s0, double s1) {
      const int n = std::max(1, static_cast<int>(std::lround(total * (s1 - s0) / dt_)));
      for (int k = 1; k <= n; ++k) {
        // Skewed minimum jerk (t^skew): the speed peaks before the middle.
        const double t = std::pow(static_cast<double>(k) / n, st_.velocity_skew);
        const double s = s0 + (s1 - s0) * min_jerk(t);
        hand_dir_ = (dir_from + s * (dir - dir_from)).normalized();
        if (scene_.held() < 0)
          aperture_ =
              aperture_from + (open_aperture(next_grasp) - aperture_from) * std::min(1.0, s / 0.4);
        tcp_ = path.at(s) + past * min_jerk((s - 0.5) / 0.5);
        emit(tcp_ + rng_.normal3(profile_.tremor));
      }
    };
    part(0.0, split);
    if (hesitate) {
      still(rng_.uniform(0.15, 0.5), next_grasp);
      part(split, 1.0);
    }
    if (overshoot) straight(tcp_, end, rng_.uniform(0.25, 0.5));  // the correction
    tcp_ = end;
  }

  /// A short straight minimum-jerk movement (homing-in, correction).
  void straight(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double seconds) {
    const int n = std::max(1, static_cast<int>(std::lround(seconds / dt_)));
    for (int k = 1; k <= n; ++k) {
      tcp_ = from + (to - from) * min_jerk(static_cast<double>(k) / n);
      emit(tcp_ + rng_.normal3(profile_.tremor));
    }
    tcp_ = to;
  }

  /// The hand resting near where it let go, drifting slowly (a few cm).
  void linger(double seconds) {
    const Eigen::Vector3d drift(rng_.normal(0.0, 0.01), rng_.normal(0.0, 0.01),
                                rng_.uniform(0.0, 0.03));
    straight(tcp_, tcp_ + drift, seconds);
  }

  bool close_to(int object, double to) {
    const double from = aperture_;
    const int n = std::max(1, static_cast<int>(std::lround(profile_.close_duration / dt_)));
    for (int k = 1; k <= n; ++k) {
      aperture_ = from + (to - from) * min_jerk(static_cast<double>(k) / n);
      scene_.set_gap(gap_of(aperture_));
      scene_.try_hold(object);
      emit(tcp_ + rng_.normal3(profile_.tremor));
    }
    return scene_.held() == object;
  }

  void change_aperture(double to, double seconds) {
    const double from = aperture_;
    const int n = std::max(1, static_cast<int>(std::lround(seconds / dt_)));
    for (int k = 1; k <= n; ++k) {
      aperture_ = from + (to - from) * min_jerk(static_cast<double>(k) / n);
      scene_.set_gap(gap_of(aperture_));
      emit(tcp_ + rng_.normal3(profile_.tremor));
    }
  }

  void emit(const Eigen::Vector3d& tcp) {
    scene_.set_tcp(tcp);
    scene_.step(dt_);
    time_ += dt_;
    const Eigen::Vector3d base = scene_.model().gripper().finger_axis;
    const Eigen::Vector3d axis(std::cos(yaw_) * base.x() - std::sin(yaw_) * base.y(),
                               std::sin(yaw_) * base.x() + std::cos(yaw_) * base.y(), base.z());
    frames_.push_back(
        recorded_row(scene_, recorded_, tcp, tcp + hand_dir_ * hand_length_, axis, aperture_));
  }

  Scene& scene_;
  const Profile& profile_;
  const HumanStyle& st_;
  Rng& rng_;
  double dt_;
  double hand_length_;
  RecordedColumns recorded_;
  double speed_ = 0.2, curvature_ = 0.0, lift_ = 0.05, bulge_side_ = 1.0, tilt_ = 0.0;
  double azimuth_offset_ = 0.0, grasp_height_ = 0.5, approach_distance_ = 0.05;
  double clearance_ = 0.05, release_dx_ = 0.0, release_dy_ = 0.0, yaw_ = 0.0;
  bool miss_ = false;
  double wobble_phase_ = 0.0;
  std::set<int> missed_;
  int reached_ = -1;  // the object the last move reached for
  Eigen::Vector3d tcp_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d hand_dir_ = Eigen::Vector3d::UnitZ();
  double aperture_ = 0.0;
  double time_ = 0.0;
  std::vector<std::vector<Eigen::Vector3d>> frames_;
};

}  // namespace

std::unique_ptr<HandMotion> make_humanlike_motion(Scene& scene, const Profile& profile, Rng& rng,
                                                  double fps, const Eigen::Vector3d& wrist_offset,
                                                  double /*speed_factor: style.speed is drawn*/,
                                                  const RecordedColumns& recorded) {
  return std::make_unique<HumanlikeMotion>(scene, profile, rng, fps, wrist_offset, recorded);
}

}  // namespace ilbert::tabletop
