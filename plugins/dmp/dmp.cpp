#include "dmp/dmp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ilbert::dmp {

namespace {

// The centred moving average of `w` frames, the window shrinking symmetrically
// at both ends so that the first and last frames (x0 and g) stay as shown.
Eigen::VectorXd smoothed(const Eigen::VectorXd& y, int w) {
  const long n = y.size();
  const long half = std::max(0, w / 2);
  Eigen::VectorXd out(n);
  for (long k = 0; k < n; ++k) {
    const long h = std::min({half, k, n - 1 - k});
    out[k] = y.segment(k - h, 2 * h + 1).mean();
  }
  return out;
}

// Central differences, one-sided at the ends.
Eigen::VectorXd derivative(const Eigen::VectorXd& y, double dt) {
  const long n = y.size();
  Eigen::VectorXd d(n);
  for (long k = 0; k < n; ++k) {
    const long a = std::max(0L, k - 1), b = std::min(n - 1, k + 1);
    d[k] = (y[b] - y[a]) / ((b - a) * dt);
  }
  return d;
}

std::vector<double> to_list(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

}  // namespace

MotionSample without_pauses(const MotionSample& smp, const DmpParams& p) {
  const long n = smp.points.rows();
  if (n < 3 || !(smp.fps > 0) || !(p.pause_speed > 0) || !(p.pause_s > 0)) return smp;
  const double dt = 1.0 / smp.fps;
  const bool aperture = smp.points.col(3).allFinite();
  const int dims = aperture ? 4 : 3;
  // Tremor and tracking jitter are averaged out first.
  Eigen::MatrixXd y(n, dims);
  for (int d = 0; d < dims; ++d) y.col(d) = smoothed(smp.points.col(d), p.smooth);
  // Still: over a window of pause_s / 2 neither the hand nor the fingers
  // moved faster than pause_speed.
  const long h = std::max(1L, std::lround(p.pause_s / 4.0 / dt));
  std::vector<char> still(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) {
    const long a = std::max(0L, k - h), b = std::min(n - 1, k + h);
    const double span = (b - a) * dt;
    const double hand = (y.row(b).head<3>() - y.row(a).head<3>()).norm() / span;
    const double fingers = aperture ? std::abs(y(b, 3) - y(a, 3)) / span : 0.0;
    still[static_cast<std::size_t>(k)] = hand < p.pause_speed && fingers < p.pause_speed;
  }
  // A pause: a run of still frames of at least pause_s that stays within
  // the distance a window's motion at pause_speed covers (a slow drift is
  // motion, not a pause). Its frames but the first are left out, so the
  // frames on both sides of it lie that close together.
  const double radius = p.pause_speed * p.pause_s / 2.0;
  const long min_frames = std::max(2L, std::lround(p.pause_s / dt));
  std::vector<long> keep;
  for (long k = 0; k < n;) {
    long end = k + 1;
    if (still[static_cast<std::size_t>(k)])
      while (end < n && still[static_cast<std::size_t>(end)] &&
             (y.row(end) - y.row(k)).cwiseAbs().maxCoeff() <= radius)
        ++end;
    keep.push_back(k);
    if (end - k < min_frames)
      for (long j = k + 1; j < end; ++j) keep.push_back(j);
    k = end;
  }
  if (keep.back() != n - 1) keep.push_back(n - 1);
  if (static_cast<long>(keep.size()) == n) return smp;
  MotionSample out{smp.demo, smp.fps, Eigen::Matrix<double, Eigen::Dynamic, 4>(keep.size(), 4)};
  for (std::size_t j = 0; j < keep.size(); ++j) out.points.row(j) = smp.points.row(keep[j]);
  return out;
}

Dmp::Dmp(const DmpParams& p) : params(p) {
  const int n = std::max(2, p.basis);
  params.basis = n;
  centres.resize(n);
  widths.resize(n);
  // Centres equally spaced in time over [0, tau]: c_i = s(i tau / (n - 1)).
  for (int i = 0; i < n; ++i) centres[i] = std::exp(-p.alpha * i / (n - 1.0));
  // Neighbours overlap at exp(-1) of their peak.
  for (int i = 0; i + 1 < n; ++i) widths[i] = 1.0 / std::pow(centres[i + 1] - centres[i], 2);
  widths[n - 1] = widths[n - 2];
  num = Eigen::Matrix<double, kDims, Eigen::Dynamic>::Zero(kDims, n);
  den = num;
  weights = num;
}

void Dmp::add(const std::vector<MotionSample>& samples) {
  if (samples.empty()) return;
  const double K = params.stiffness(), D = params.damping;
  bool all_aperture = segments == 0 || aperture;
  for (const auto& smp : samples) {
    if (smp.points.rows() < 2 || !(smp.fps > 0))
      throw InputError("dmp: a segment of " + smp.demo + " has " +
                       std::to_string(smp.points.rows()) + " frames at " + std::to_string(smp.fps) +
                       " fps; a motion needs at least 2 frames");
    if (!smp.points.col(3).allFinite()) all_aperture = false;
  }
  double tau_sum = tau * segments;
  Eigen::Vector4d start_sum = start * segments, goal_sum = goal * segments;
  for (const auto& shown : samples) {
    const MotionSample smp = without_pauses(shown, params);
    const long n = smp.points.rows();
    const double dt = 1.0 / smp.fps;
    const double T = (n - 1) * dt;
    tau_sum += T;
    const int dims = all_aperture ? kDims : 3;
    Eigen::MatrixXd target(n, dims);  // the forcing term each frame asks for
    for (int d = 0; d < dims; ++d) {
      const Eigen::VectorXd y = smoothed(smp.points.col(d), params.smooth);
      const Eigen::VectorXd yd = derivative(y, dt);
      const Eigen::VectorXd ydd = derivative(yd, dt);
      const double y0 = y[0], g = y[n - 1];
      start_sum[d] += y0;
      goal_sum[d] += g;
      for (long k = 0; k < n; ++k) {
        const double s = std::exp(-params.alpha * (k * dt) / T);
        // The transformation system solved for f with x = y, v = T dy/dt,
        // tau dv/dt = T^2 d2y/dt2.
        target(k, d) = (T * T * ydd[k] + D * T * yd[k]) / K - (g - y[k]) + (g - y0) * s;
      }
    }
    // The basis activations depend on the phase only: once per frame.
    for (long k = 0; k < n; ++k) {
      const double s = std::exp(-params.alpha * (k * dt) / T);
      for (int i = 0; i < params.basis; ++i) {
        const double psi = std::exp(-widths[i] * (s - centres[i]) * (s - centres[i]));
        for (int d = 0; d < dims; ++d) num(d, i) += s * psi * target(k, d);
        den.col(i).head(dims).array() += s * s * psi;
      }
    }
  }
  segments += static_cast<int>(samples.size());
  aperture = all_aperture;
  tau = tau_sum / segments;
  start = start_sum / segments;
  goal = goal_sum / segments;
  if (!aperture) {
    start[3] = goal[3] = 0.0;
    num.row(3).setZero();
    den.row(3).setZero();
  }
  // A basis no frame reached (den 0) keeps weight 0.
  weights = num.array() / (den.array() + 1e-12);
}

Eigen::Vector4d Dmp::forcing(double s_in) const {
  // Past the demonstrated duration (s below exp(-alpha)) the regression has
  // no frame; the last basis alone would carry the segment's final forcing
  // (a person's hand still moving where the segment was cut) on and on.
  // There f fades out as (s / s_end)^8: a fifth of tau later it is gone, and
  // the spring alone settles on g.
  const double s_end = std::exp(-params.alpha);
  const double s = std::max(s_in, s_end);
  const double fade = s_in < s_end ? std::pow(s_in / s_end, 8) : 1.0;
  double sum = 0.0;
  Eigen::Vector4d f = Eigen::Vector4d::Zero();
  for (int i = 0; i < params.basis; ++i) {
    const double psi = std::exp(-widths[i] * (s - centres[i]) * (s - centres[i]));
    sum += psi;
    f += psi * weights.col(i);
  }
  return sum > 1e-300 ? Eigen::Vector4d(f * (s * fade / sum)) : Eigen::Vector4d::Zero();
}

void Dmp::step(State& st, const Eigen::Vector4d& x0, const Eigen::Vector4d& g, double tau_run,
               double dt) const {
  const double K = params.stiffness(), D = params.damping;
  const Eigen::Vector4d f = forcing(st.s);
  // Semi-implicit Euler: the new velocity moves the position (stable for
  // K dt^2 / tau^2 well below 1 at the step sizes used).
  st.v += (K * (g - st.x) - D * st.v - K * (g - x0) * st.s + K * f) * (dt / tau_run);
  st.x += st.v * (dt / tau_run);
  st.s -= params.alpha * st.s * (dt / tau_run);
}

std::vector<Waypoint> Dmp::rollout(const Eigen::Vector4d& x0_in, const Eigen::Vector4d& g_in,
                                   const MotionLimits& limits) const {
  Eigen::Vector4d x0 = x0_in, g = g_in;
  if (!aperture || !std::isfinite(x0[3])) {
    // Without a learned aperture the fingers stay; an unknown start aperture
    // starts where the demonstrations started.
    if (!aperture)
      g[3] = x0[3] = 0.0;
    else
      x0[3] = start[3];
  }
  return integrate(State{x0, Eigen::Vector4d::Zero(), 1.0}, x0, g, 0.0, limits);
}

std::vector<Waypoint> Dmp::plan(const Eigen::Vector4d& from, const MotionLimits& limits) const {
  // The learned motion itself, from the learned start, sampled as a rollout
  // samples it: where along it is the hand now?
  const double run_tau = std::max(tau, 1e-3);
  const double dt = std::min(params.step_s, run_tau / 50.0);
  Eigen::Vector4d g = goal, x0 = start;
  if (!aperture) g[3] = x0[3] = 0.0;
  State st{x0, Eigen::Vector4d::Zero(), 1.0}, nearest = st;
  double t = 0.0, t_nearest = 0.0;
  double best = (from.head<3>() - x0.head<3>()).norm();
  while (t < run_tau) {
    step(st, x0, g, run_tau, dt);
    t += dt;
    if (const double dist = (from.head<3>() - st.x.head<3>()).norm(); dist < best) {
      best = dist;
      nearest = st;
      t_nearest = t;
    }
  }
  if (t_nearest == 0.0) return rollout(from, g, limits);
  // Resumed there: the motion from here on, displaced by where the hand is
  // (the transformation system of the learned start moved by the same).
  State resumed = nearest;
  resumed.x.head<3>() = from.head<3>();
  Eigen::Vector4d x0_moved = x0;
  x0_moved.head<3>() += from.head<3>() - nearest.x.head<3>();
  if (aperture && std::isfinite(from[3])) {
    resumed.x[3] = from[3];
    x0_moved[3] += from[3] - nearest.x[3];
  }
  return integrate(resumed, x0_moved, g, t_nearest, limits);
}

std::vector<Waypoint> Dmp::integrate(State st, const Eigen::Vector4d& x0, const Eigen::Vector4d& g,
                                     double t0, const MotionLimits& limits) const {
  const double run_tau = std::max(tau, 1e-3);
  const double dt = std::min(params.step_s, run_tau / 50.0);
  const double every = std::max(params.waypoint_s, dt);
  std::vector<Waypoint> out;
  auto emit = [&](double t, const Eigen::Vector4d& x) {
    out.push_back(Waypoint{t, x.head<3>(), aperture ? x[3] : std::nan("")});
  };
  emit(0.0, st.x);
  double t = 0.0, next = every;
  // The phase runs out at run_tau after its start (t0 of it already gone).
  const double rest = std::max(0.0, run_tau - t0), cap = rest + run_tau;
  while (t < cap) {
    step(st, x0, g, run_tau, dt);
    t += dt;
    const bool converged = t >= rest && (st.x - g).cwiseAbs().maxCoeff() < params.goal_tolerance;
    if (converged) break;
    if (t + 1e-12 >= next) {
      emit(t, st.x);
      next += every;
    }
  }
  // The goal itself ends the motion: the integration stopped within
  // goal_tolerance of it.
  if (out.size() > 1 && t - out.back().t < every / 2) out.pop_back();
  emit(t, g);
  const double k = time_scale(out, limits);
  if (k > 1.0)
    for (auto& w : out) w.t *= k;
  return out;
}

double time_scale(const std::vector<Waypoint>& pts, const MotionLimits& limits) {
  double k = 1.0;
  Eigen::Vector3d previous_v = Eigen::Vector3d::Zero();
  double previous_t = 0.0;
  for (std::size_t j = 1; j < pts.size(); ++j) {
    const double dt = pts[j].t - pts[j - 1].t;
    if (!(dt > 0)) continue;
    const Eigen::Vector3d v = (pts[j].position - pts[j - 1].position) / dt;
    if (limits.max_speed > 0) k = std::max(k, v.norm() / limits.max_speed);
    if (limits.max_aperture_speed > 0 && std::isfinite(pts[j].aperture))
      k = std::max(
          k, std::abs(pts[j].aperture - pts[j - 1].aperture) / dt / limits.max_aperture_speed);
    const double mid_t = 0.5 * (pts[j].t + pts[j - 1].t);
    if (limits.max_acceleration > 0 && j > 1) {
      const double a = (v - previous_v).norm() / (mid_t - previous_t);
      k = std::max(k, std::sqrt(a / limits.max_acceleration));
    }
    previous_v = v;
    previous_t = mid_t;
  }
  return k;
}

YAML::Node Dmp::to_yaml() const {
  YAML::Node n;
  n["format"] = kFormat;
  n["basis"] = params.basis;
  n["alpha"] = params.alpha;
  n["damping"] = params.damping;
  n["segments"] = segments;
  n["tau"] = tau;
  n["aperture"] = aperture;
  n["start"] = to_list(start);
  n["goal"] = to_list(goal);
  for (int d = 0; d < kDims; ++d) {
    n["num"].push_back(to_list(num.row(d).transpose()));
    n["den"].push_back(to_list(den.row(d).transpose()));
  }
  return n;
}

Dmp Dmp::from_yaml(const YAML::Node& node, const DmpParams& defaults, const SourceLocation& where) {
  auto bad = [&](const std::string& why) {
    return InputError(where, "not a dmp motion (" + why + ")");
  };
  if (!node || !node.IsMap()) throw bad("not a map");
  try {
    if (!node["format"] || node["format"].as<int>() != kFormat)
      throw bad("format must be " + std::to_string(kFormat));
    DmpParams p = defaults;
    p.basis = node["basis"].as<int>();
    p.alpha = node["alpha"].as<double>();
    p.damping = node["damping"].as<double>();
    if (p.basis < 2 || !(p.alpha > 0) || !(p.damping > 0)) throw bad("basis, alpha or damping");
    Dmp d(p);
    d.segments = node["segments"].as<int>();
    d.tau = node["tau"].as<double>();
    d.aperture = node["aperture"].as<bool>();
    const auto start = node["start"].as<std::vector<double>>();
    const auto goal = node["goal"].as<std::vector<double>>();
    if (start.size() != kDims || goal.size() != kDims) throw bad("start and goal need 4 values");
    for (int k = 0; k < kDims; ++k) {
      d.start[k] = start[k];
      d.goal[k] = goal[k];
    }
    if (!node["num"] || !node["den"] || node["num"].size() != kDims || node["den"].size() != kDims)
      throw bad("num and den need 4 rows");
    for (int r = 0; r < kDims; ++r) {
      const auto nr = node["num"][r].as<std::vector<double>>();
      const auto dr = node["den"][r].as<std::vector<double>>();
      if (static_cast<int>(nr.size()) != p.basis || static_cast<int>(dr.size()) != p.basis)
        throw bad("a row of num or den has not `basis` values");
      for (int i = 0; i < p.basis; ++i) {
        d.num(r, i) = nr[i];
        d.den(r, i) = dr[i];
      }
    }
    if (d.segments < 1 || !(d.tau > 0) || !d.start.allFinite() || !d.goal.allFinite())
      throw bad("segments, tau, start or goal");
    d.weights = d.num.array() / (d.den.array() + 1e-12);
    return d;
  } catch (const YAML::Exception& e) {
    throw bad(e.what());
  }
}

}  // namespace ilbert::dmp
