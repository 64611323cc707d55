// Synthetic labelled feature series: see trash_features.hpp.
#include "support/trash_features.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>

namespace ilbert::testing {

namespace {

// Minimum-jerk progress 0..1 for s in 0..1.
double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

// Centred moving average with a shrinking window at the ends.
void smooth_columns(Eigen::MatrixXd& m, int window) {
  if (window <= 1) return;
  const int half = window / 2;
  Eigen::MatrixXd out = m;
  for (int c = 0; c < m.cols(); ++c)
    for (int r = 0; r < m.rows(); ++r) {
      const int a = std::max(0, r - half),
                b = std::min<int>(static_cast<int>(m.rows()) - 1, r + half);
      out(r, c) = m.col(c).segment(a, b - a + 1).mean();
    }
  m = out;
}

struct Frame {
  Eigen::Vector3d wrist, trash, can, lid;
  double fingers;
};

}  // namespace

const std::vector<std::string>& trash_feature_names() {
  static const std::vector<std::string> names{"dis_xy_trashcan_lid",  "dis_xy_trash_trashcan",
                                              "dis_z_trash_trashcan", "dis_hand_trash",
                                              "dis_fingers",          "dis_hand_lid"};
  return names;
}

const std::vector<std::string>& trash_action_names() {
  static const std::vector<std::string> names{"move_to_trash", "grasp_trash", "move_to_trashcan",
                                              "release_trash"};
  return names;
}

Demonstration make_trash_demo(std::uint64_t seed, const TrashDemoStyle& style) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> spread(-style.trash_spread, style.trash_spread);
  std::uniform_real_distribution<double> jitter(-0.01, 0.01);
  std::normal_distribution<double> noise(0.0, style.noise);

  const Eigen::Vector3d home(0.10 + jitter(rng), 0.0 + jitter(rng), 0.30);
  const Eigen::Vector3d can(0.60, 0.30, 0.10);  // trashcan centre (20 cm tall)
  const Eigen::Vector3d lid(0.80, 0.50, 0.01);  // set aside, never touched
  const Eigen::Vector3d trash0(0.30 + spread(rng), -0.10 + spread(rng), 0.02);
  const Eigen::Vector3d grip_offset(0, 0, 0.04);  // wrist above the trash when holding it
  const Eigen::Vector3d above_can = can + Eigen::Vector3d(jitter(rng), jitter(rng), 0.30);
  const double open = style.finger_open + 0.5 * jitter(rng);

  std::vector<Frame> frames;
  Segmentation segs;
  auto segment = [&](const std::string& action, int n, auto&& fill) {
    const int first = static_cast<int>(frames.size());
    for (int i = 0; i < n; ++i) frames.push_back(fill(static_cast<double>(i) / (n - 1), i));
    segs.push_back(Segment{action, first, static_cast<int>(frames.size()) - 1});
  };
  Frame f{home, trash0, can, lid, open};
  if (style.idle_frames > 0) segment("nothing", style.idle_frames, [&](double, int) { return f; });

  const Eigen::Vector3d start = f.wrist;
  const Eigen::Vector3d reach = trash0 + grip_offset;
  segment("move_to_trash", style.move_frames, [&](double s, int) {
    Frame g = f;
    g.wrist = start + min_jerk(s) * (reach - start);
    return g;
  });
  f.wrist = reach;

  segment("grasp_trash", style.grasp_frames, [&](double, int i) {
    Frame g = f;
    const double s = static_cast<double>(i - style.close_delay) / std::max(1, style.close_frames);
    g.fingers = open + min_jerk(s) * (style.finger_closed - open);
    return g;
  });
  f.fingers = style.finger_closed;

  segment("move_to_trashcan", style.move_frames, [&](double s, int) {
    Frame g = f;
    g.wrist = reach + min_jerk(s) * (above_can - reach);
    g.trash = g.wrist - grip_offset;
    return g;
  });
  f.wrist = above_can;
  f.trash = above_can - grip_offset;

  const Eigen::Vector3d drop_from = f.trash;
  const Eigen::Vector3d drop_to(above_can.x(), above_can.y(), 0.03);  // the can's bottom
  segment("release_trash", style.release_frames, [&](double, int i) {
    Frame g = f;
    g.fingers = style.finger_closed + min_jerk(i / 8.0) * (open - style.finger_closed);
    g.trash = drop_from + min_jerk((i - 4) / 6.0) * (drop_to - drop_from);
    return g;
  });
  f.fingers = open;
  f.trash = drop_to;
  if (style.idle_frames > 0) segment("nothing", style.idle_frames, [&](double, int) { return f; });

  Demonstration d;
  d.id = "trash_s" + std::to_string(seed);
  d.segments = segs;
  d.features.fps = 30.0;
  d.features.names = trash_feature_names();
  d.features.values.resize(static_cast<int>(frames.size()), 6);
  auto xy = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return (a - b).head<2>().norm();
  };
  for (int r = 0; r < static_cast<int>(frames.size()); ++r) {
    const Frame& g = frames[static_cast<std::size_t>(r)];
    d.features.values(r, 0) = xy(g.can, g.lid);
    d.features.values(r, 1) = xy(g.trash, g.can);
    d.features.values(r, 2) = g.trash.z() - g.can.z();
    d.features.values(r, 3) = (g.wrist - g.trash).norm();
    d.features.values(r, 4) = g.fingers;
    d.features.values(r, 5) = (g.wrist - g.lid).norm();
    for (int c = 0; c < 6; ++c) d.features.values(r, c) += noise(rng);
  }
  smooth_columns(d.features.values, style.smooth);
  return d;
}

std::vector<Demonstration> make_trash_demos(int count, std::uint64_t seed,
                                            const TrashDemoStyle& style) {
  std::vector<Demonstration> demos;
  for (int i = 0; i < count; ++i)
    demos.push_back(make_trash_demo(seed + static_cast<std::uint64_t>(i), style));
  return demos;
}

std::vector<Demonstration> make_chain_demos(int demos, int actions, int features,
                                            std::uint64_t seed) {
  constexpr int kFrames = 12;  // per action: 3 still, 6 moving, 3 still
  constexpr double kLevel = 0.2;
  std::vector<Demonstration> out;
  for (int d = 0; d < demos; ++d) {
    std::mt19937_64 rng(seed + static_cast<std::uint64_t>(d));
    std::normal_distribution<double> noise(0.0, 0.001);
    Demonstration demo;
    demo.id = "chain_d" + std::to_string(d);
    demo.features.names.clear();
    for (int f = 0; f < features; ++f) demo.features.names.push_back("f" + std::to_string(f));
    demo.features.values.resize(actions * kFrames, features);
    std::vector<double> level(static_cast<std::size_t>(features), 0.0);
    for (int a = 0; a < actions; ++a) {
      const int moved = a % features;
      for (int i = 0; i < kFrames; ++i) {
        const int r = a * kFrames + i;
        for (int f = 0; f < features; ++f) {
          double v = level[static_cast<std::size_t>(f)];
          if (f == moved) v += kLevel * min_jerk((i - 3) / 5.0);
          demo.features.values(r, f) = v + noise(rng);
        }
      }
      level[static_cast<std::size_t>(moved)] += kLevel;
      demo.segments.push_back(
          Segment{"a" + std::to_string(a), a * kFrames, a * kFrames + kFrames - 1});
    }
    out.push_back(std::move(demo));
  }
  return out;
}

conditions::LearnerParams paper_params() {
  conditions::LearnerParams p;
  p.goal = conditions::GoalMode::LastAction;
  p.pre_features = conditions::PreFeatures::All;
  p.relevance = conditions::Relevance::Paper;
  p.tau_exempt = {"dis_fingers"};
  // These features have no raised can floor (docs/simulator.md): for some
  // seeds the paper's G holds at the start, which the learner reports.
  p.goal_at_start = conditions::GoalAtStart::Warn;
  return p;
}

}  // namespace ilbert::testing
