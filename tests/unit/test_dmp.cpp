// Discrete DMPs (plugins/dmp): reproduction, goal adaptation, the envelope
// of noisy demonstrations, learning on from earlier demonstrations, time
// scaling to the robot's limits.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "dmp/dmp.hpp"

namespace ilbert {
namespace {

using dmp::Dmp;

double min_jerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

// A reach over 2 s: from x0 to g along a min-jerk profile, lifted 5 cm in
// the middle, the fingers closing from 14 to 8 cm.
Eigen::Vector4d reach(double u, const Eigen::Vector3d& x0, const Eigen::Vector3d& g) {
  Eigen::Vector4d p;
  p.head<3>() = x0 + min_jerk(u) * (g - x0);
  p.z() += 0.05 * std::pow(std::sin(std::numbers::pi * std::clamp(u, 0.0, 1.0)), 2);
  p[3] = 0.14 - 0.06 * min_jerk(u);
  return p;
}

MotionSample sample_of(double seconds, double fps, const std::function<Eigen::Vector4d(double)>& f,
                       const std::string& id = "d") {
  const int n = static_cast<int>(std::lround(seconds * fps)) + 1;
  MotionSample s;
  s.demo = id;
  s.fps = fps;
  s.points.resize(n, 4);
  for (int k = 0; k < n; ++k) s.points.row(k) = f(k / (n - 1.0)).transpose();
  return s;
}

// The rollout's position at time t (linear between waypoints).
Eigen::Vector4d at(const std::vector<Waypoint>& w, double t) {
  std::size_t k = 1;
  while (k + 1 < w.size() && w[k].t < t) ++k;
  const double u = std::clamp((t - w[k - 1].t) / (w[k].t - w[k - 1].t), 0.0, 1.0);
  Eigen::Vector4d p;
  p.head<3>() = w[k - 1].position + u * (w[k].position - w[k - 1].position);
  p[3] = w[k - 1].aperture + u * (w[k].aperture - w[k - 1].aperture);
  return p;
}

const Eigen::Vector3d kStart(0.30, 0.10, 0.40), kGoal(0.02, -0.01, 0.03);

TEST_CASE("a DMP learned from one trajectory reproduces it within 2 mm", "[dmp]") {
  const MotionSample demo = sample_of(2.0, 30, [](double u) { return reach(u, kStart, kGoal); });
  Dmp d;
  d.add({demo});
  CHECK(d.tau == Approx(2.0));
  CHECK(d.aperture);
  const Eigen::Vector4d x0 = demo.points.row(0).transpose();
  const auto w = d.rollout(x0, d.goal, {});
  double sq = 0.0;
  for (int k = 0; k < demo.points.rows(); ++k) {
    const Eigen::Vector4d p = at(w, k / 30.0);
    sq += (p.head<3>() - demo.points.row(k).head<3>().transpose()).squaredNorm();
  }
  const double rms = std::sqrt(sq / demo.points.rows());
  INFO("RMS " << rms * 1000 << " mm");
  CHECK(rms < 0.002);
  // The aperture too (it is one more dimension of the same system).
  CHECK(std::abs(at(w, 1.0)[3] - reach(0.5, kStart, kGoal)[3]) < 0.002);
}

TEST_CASE("a DMP reaches a moved goal exactly, from a moved start", "[dmp]") {
  const MotionSample demo = sample_of(2.0, 30, [](double u) { return reach(u, kStart, kGoal); });
  Dmp d;
  d.add({demo});
  Eigen::Vector4d x0 = demo.points.row(0).transpose(), g = d.goal;
  x0.head<3>() += Eigen::Vector3d(-0.05, 0.08, 0.02);
  g.head<3>() += Eigen::Vector3d(0.10, -0.05, 0.03);
  g[3] = 0.05;
  const auto w = d.rollout(x0, g, {});
  REQUIRE(w.size() > 10);
  CHECK((w.front().position - x0.head<3>()).norm() == 0.0);
  CHECK((w.back().position - g.head<3>()).norm() == 0.0);
  CHECK(w.back().aperture == g[3]);
  // The integration itself got there: the waypoint before the goal lies
  // within the goal tolerance, and the motion ends within 2 tau.
  CHECK((w[w.size() - 2].position - g.head<3>()).cwiseAbs().maxCoeff() < 2e-3);
  CHECK(w.back().t <= 2.0 * d.tau + 1e-9);
  // The shape carries over: it still lifts in the middle.
  const double straight = x0.z() + 0.5 * (g.z() - x0.z());
  CHECK(at(w, 1.0).z() > straight + 0.02);
}

TEST_CASE("a DMP learned from three noisy demonstrations stays within their envelope", "[dmp]") {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.001);
  std::uniform_real_distribution<double> bump(-0.01, 0.01);
  std::vector<MotionSample> demos;
  const double durations[] = {1.8, 2.0, 2.3};
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d b(bump(rng), bump(rng), bump(rng));
    const Eigen::Vector3d s0 = kStart + Eigen::Vector3d(bump(rng), bump(rng), 0.0);
    const Eigen::Vector3d g0 = kGoal + Eigen::Vector3d(bump(rng), bump(rng), 0.0) * 0.3;
    demos.push_back(sample_of(
        durations[i], 30,
        [&](double u) {
          Eigen::Vector4d p = reach(u, s0, g0);
          p.head<3>() += b * std::pow(std::sin(std::numbers::pi * u), 2);      // their own path
          p.head<3>() += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));  // tracking
          return p;
        },
        "d" + std::to_string(i)));
  }
  Dmp d;
  d.add(demos);
  CHECK(d.segments == 3);
  const auto w = d.rollout(d.start, d.goal, {});
  // The envelope at each phase u = t / T of every demonstration.
  const int steps = 50;
  int outside = 0;
  for (int j = 0; j <= steps; ++j) {
    const double u = static_cast<double>(j) / steps;
    const Eigen::Vector4d p = at(w, u * d.tau);
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (const auto& s : demos) {
      const double k = u * (s.points.rows() - 1);
      const long k0 = static_cast<long>(std::floor(k)),
                 k1 = std::min<long>(k0 + 1, s.points.rows() - 1);
      const Eigen::Vector3d q =
          s.points.row(k0).head<3>().transpose() +
          (k - k0) * (s.points.row(k1).head<3>() - s.points.row(k0).head<3>()).transpose();
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    // 1 mm beyond the envelope: the tracking noise of one frame.
    for (int a = 0; a < 3; ++a) {
      const bool in = p[a] >= lo[a] - 0.001 && p[a] <= hi[a] + 0.001;
      if (!in) {
        UNSCOPED_INFO("u " << u << " axis " << a << ": " << p[a] << " not in [" << lo[a] << ", "
                           << hi[a] << "]");
        ++outside;
      }
    }
  }
  CHECK(outside == 0);
}

TEST_CASE("a DMP learned on from earlier demonstrations equals one learned from all at once",
          "[dmp]") {
  std::vector<MotionSample> demos;
  for (int i = 0; i < 3; ++i)
    demos.push_back(sample_of(1.5 + 0.3 * i, 30, [&](double u) {
      return reach(u, kStart + Eigen::Vector3d(0.02 * i, 0, 0), kGoal);
    }));
  Dmp all;
  all.add(demos);
  Dmp first;
  first.add({demos[0], demos[1]});
  // Through motions.yaml's form, as refinement does.
  Dmp on = Dmp::from_yaml(first.to_yaml(), {}, SourceLocation{"motions.yaml"});
  on.add({demos[2]});
  CHECK(on.segments == 3);
  CHECK(on.tau == Approx(all.tau));
  CHECK((on.goal - all.goal).norm() < 1e-12);
  CHECK((on.weights - all.weights).cwiseAbs().maxCoeff() <
        1e-9 * (1 + all.weights.cwiseAbs().maxCoeff()));
}

TEST_CASE("a DMP rollout is time-scaled to the robot's limits", "[dmp]") {
  const MotionSample demo = sample_of(0.8, 30, [](double u) { return reach(u, kStart, kGoal); });
  Dmp d;
  d.add({demo});
  const MotionLimits limits{0.25, 1.0, 0.1};
  const auto free = d.rollout(d.start, d.goal, {});
  const auto w = d.rollout(d.start, d.goal, limits);
  REQUIRE(free.size() == w.size());
  CHECK(dmp::time_scale(free, limits) > 1.5);  // the person was faster than the robot may be
  CHECK(dmp::time_scale(w, limits) == Approx(1.0).margin(1e-9));
  CHECK(w.back().t > free.back().t);
  for (std::size_t k = 1; k < w.size(); ++k) {
    const double dt = w[k].t - w[k - 1].t;
    CHECK((w[k].position - w[k - 1].position).norm() / dt <= limits.max_speed * (1 + 1e-9));
    CHECK(std::abs(w[k].aperture - w[k - 1].aperture) / dt <=
          limits.max_aperture_speed * (1 + 1e-9));
    // Same path, slower.
    CHECK((w[k].position - free[k].position).norm() < 1e-12);
  }
}

TEST_CASE("a DMP without an aperture leaves the fingers alone; bad params are refused", "[dmp]") {
  MotionSample s = sample_of(1.0, 30, [](double u) { return reach(u, kStart, kGoal); });
  s.points.col(3).setConstant(std::nan(""));
  Dmp d;
  d.add({s});
  CHECK_FALSE(d.aperture);
  const auto w = d.rollout(d.start, d.goal, {});
  CHECK(std::isnan(w.back().aperture));
  const SourceLocation at{"motions.yaml", 3, 5};
  CHECK_THROWS_WITH(Dmp::from_yaml(YAML::Load("{format: 2}"), {}, at),
                    Catch::Contains("motions.yaml:3:5") && Catch::Contains("format must be 1"));
  YAML::Node broken = d.to_yaml();
  broken["num"][0].push_back(1.0);
  CHECK_THROWS_WITH(Dmp::from_yaml(broken, {}, at), Catch::Contains("num or den"));
  MotionSample one;
  one.points.resize(1, 4);
  CHECK_THROWS_AS(d.add({one}), InputError);
}

// A reach that stops half-way for `pause` seconds (the hand still, with a
// tremor of 0.8 mm), then goes on: two min-jerk halves of 1 s each.
MotionSample paused_reach(double pause, std::mt19937& rng) {
  std::normal_distribution<double> tremor(0.0, 0.0008);
  const Eigen::Vector3d mid = 0.5 * (kStart + kGoal) + Eigen::Vector3d(0, 0, 0.05);
  const int half = 30, still = static_cast<int>(std::lround(pause * 30));
  MotionSample s;
  s.demo = "paused";
  s.fps = 30;
  s.points.resize(2 * half + still + 1, 4);
  int k = 0;
  auto put = [&](const Eigen::Vector3d& p, double a) {
    s.points.row(k++) << p.x(), p.y(), p.z(), a;
  };
  for (int j = 0; j <= half; ++j) put(kStart + min_jerk(j / double(half)) * (mid - kStart), 0.14);
  for (int j = 0; j < still; ++j)
    put(mid + Eigen::Vector3d(tremor(rng), tremor(rng), tremor(rng)), 0.14);
  for (int j = 1; j <= half; ++j) put(mid + min_jerk(j / double(half)) * (kGoal - mid), 0.14);
  return s;
}

TEST_CASE("a DMP leaves a person's pause out: the robot moves as they moved, not as long",
          "[dmp]") {
  std::mt19937 rng(3);
  const MotionSample shown = paused_reach(1.0, rng);
  const MotionSample moved = dmp::without_pauses(shown, {});
  // The pause's frames but about one are gone; the ends stay.
  CHECK(moved.points.rows() <= shown.points.rows() - 25);
  CHECK(moved.points.rows() >=
        55);  // two min-jerk halves of 31 frames, their slow ends at the pause aside
  CHECK((moved.points.row(0) - shown.points.row(0)).norm() == 0.0);
  CHECK((moved.points.bottomRows(1) - shown.points.bottomRows(1)).norm() == 0.0);
  // No two neighbouring frames left lie further apart than the hand moves.
  for (long k = 1; k < moved.points.rows(); ++k)
    CHECK((moved.points.row(k) - moved.points.row(k - 1)).head<3>().norm() < 0.02);
  Dmp d;
  d.add({shown});
  CHECK(d.tau < 2.3);  // 2 s of motion; with the pause 3 s
  dmp::DmpParams every_frame;
  every_frame.pause_speed = 0.0;
  Dmp slow(every_frame);
  slow.add({shown});
  CHECK(slow.tau == Approx(3.0));
  // A motion without a pause keeps every frame: the min-jerk ends are slow
  // but short, and a steady slow motion is motion.
  const MotionSample reach_only =
      sample_of(2.0, 30, [](double u) { return reach(u, kStart, kGoal); });
  CHECK(dmp::without_pauses(reach_only, {}).points.rows() == reach_only.points.rows());
  const MotionSample creep = sample_of(4.0, 30, [](double u) {
    return Eigen::Vector4d(0.1 * u, 0.0, 0.0, 0.1);  // 2.5 cm/s for 4 s
  });
  CHECK(dmp::without_pauses(creep, {}).points.rows() == creep.points.rows());
}

TEST_CASE("a DMP planned from a point along it goes on from there, not from the start", "[dmp]") {
  const MotionSample demo = sample_of(2.0, 30, [](double u) { return reach(u, kStart, kGoal); });
  Dmp d;
  d.add({demo});
  // From the learned start: the whole motion.
  const auto whole = d.plan(d.start, {});
  CHECK(whole.back().t == Approx(d.tau).margin(0.25 * d.tau));
  // Halted at 60 % of the way and started again from there (a reactive tree
  // restarting the action): the rest of the motion, along the shown path.
  Eigen::Vector4d halted = reach(0.6, kStart, kGoal);
  const auto rest = d.plan(halted, {});
  REQUIRE(rest.size() > 2);
  CHECK((rest.front().position - halted.head<3>()).norm() == 0.0);
  CHECK((rest.back().position - d.goal.head<3>()).norm() == 0.0);
  CHECK(rest.back().t < 0.6 * whole.back().t);
  auto farthest = [&](const std::vector<Waypoint>& path) {
    double off = 0.0;
    for (const auto& w : path) {
      double nearest = 1e9;
      for (int k = 0; k < demo.points.rows(); ++k)
        nearest = std::min(nearest, (w.position - demo.points.row(k).head<3>().transpose()).norm());
      off = std::max(off, nearest);
    }
    return off;
  };
  INFO("farthest from the shown path " << farthest(rest) * 1000 << " mm");
  CHECK(farthest(rest) < 0.01);
  // The rollout from there, by contrast, replays the whole motion's time:
  // what a restarted action did before.
  const auto replay = d.rollout(halted, d.goal, {});
  CHECK(replay.back().t > 0.9 * whole.back().t);
}

}  // namespace
}  // namespace ilbert
