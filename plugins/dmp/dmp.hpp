// Discrete dynamical movement primitives (Ijspeert, Nakanishi, Hoffmann,
// Pastor, Schaal 2013, in the form of their eq. 2.3 modified as in §2.1.5):
//
//   tau dv = K (g - x) - D v - K (g - x0) s + K f(s)      transformation system
//   tau dx = v
//   tau ds = -alpha s                                      canonical system
//   f(s)   = sum_i psi_i(s) w_i s / sum_i psi_i(s),  psi_i = exp(-h_i (s - c_i)^2)
//
// per dimension (hand x, y, z relative to the action's target, and the finger
// aperture). The weights come from locally weighted regression over every
// demonstrated segment; each basis keeps the sums of that regression (its
// sufficient statistics), so a later demonstration adds to a learned motion
// exactly as if it had been there from the start (docs/algorithms.md).
#pragma once

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>
#include <vector>

#include "ilbert/motion_learner.hpp"

namespace ilbert::dmp {

inline constexpr int kDims = 4;  // x, y, z, aperture
inline constexpr int kFormat = 1;

struct DmpParams {
  int basis = 50;            // basis functions per dimension
  double alpha = 5.0;        // canonical decay: s(tau) = exp(-alpha)
  double damping = 25.0;     // D; K = D^2 / 4 (critically damped)
  int smooth = 5;            // frames of the centred moving average before differentiating
  double step_s = 0.002;     // integration step of a rollout, seconds
  double waypoint_s = 0.02;  // spacing of the waypoints a rollout returns, seconds
  // A rollout continues past tau until this close to g (metres, and metres of
  // aperture), at most until 2 tau; the last waypoint is g itself.
  double goal_tolerance = 1e-3;
  // A person's pause: at least pause_s seconds over which neither the hand
  // nor the fingers move faster than pause_speed (m/s, measured over
  // pause_s/2 so that tremor and tracking jitter do not count as motion).
  // Such frames are left out before fitting: the robot moves as the person
  // moved, not as long as they hesitated.
  double pause_speed = 0.03;
  double pause_s = 0.25;
  double stiffness() const { return damping * damping / 4.0; }
};

/// A learned DMP: the regression sums of every dimension and basis, the mean
/// duration, start and goal over the segments.
struct Dmp {
  DmpParams params;
  int segments = 0;
  double tau = 1.0;                                       // mean duration, seconds
  Eigen::Vector4d start = Eigen::Vector4d::Zero();        // mean start
  Eigen::Vector4d goal = Eigen::Vector4d::Zero();         // mean goal
  bool aperture = false;                                  // dimension 3 learned
  Eigen::VectorXd centres, widths;                        // c_i, h_i
  Eigen::Matrix<double, kDims, Eigen::Dynamic> num, den;  // sum s psi f, sum s^2 psi
  Eigen::Matrix<double, kDims, Eigen::Dynamic> weights;   // num / den

  /// An empty DMP (no segment) with `params`' basis.
  explicit Dmp(const DmpParams& params = {});
  /// Adds the segments' regression sums. Throws InputError for a segment of
  /// fewer than 2 frames or a non-positive fps.
  void add(const std::vector<MotionSample>& samples);

  /// One integration step of `dt` seconds at time scale `tau`.
  struct State {
    Eigen::Vector4d x, v;  // position, scaled velocity (tau dx/dt)
    double s = 1.0;
  };
  void step(State& state, const Eigen::Vector4d& x0, const Eigen::Vector4d& g, double tau,
            double dt) const;
  /// f(s) of every dimension.
  Eigen::Vector4d forcing(double s) const;

  /// The motion from the hand's `start` to the learned goal, resumed where
  /// the learned motion passes closest to `start` (a restarted action goes on
  /// from where it was halted instead of replaying the whole motion; a start
  /// nearest the learned start begins at the beginning), time-scaled to
  /// `limits`. See rollout.
  std::vector<Waypoint> plan(const Eigen::Vector4d& start, const MotionLimits& limits) const;

  /// The motion from `x0` to `g` at the learned tau, then time-scaled to
  /// `limits` (the DMP is invariant under tau: scaling the times of the
  /// waypoints is scaling tau). Integrated past tau until within
  /// goal_tolerance of g (at most 2 tau); the last waypoint is g.
  std::vector<Waypoint> rollout(const Eigen::Vector4d& x0, const Eigen::Vector4d& g,
                                const MotionLimits& limits) const;

  YAML::Node to_yaml() const;

 private:
  // Integrates from `state` (phase state.s, elapsed phase time t0) until the
  // phase has run out and x is within goal_tolerance of g (at most 2 tau
  // after the start of the phase); the first waypoint is state.x at t = 0,
  // the last g.
  std::vector<Waypoint> integrate(State state, const Eigen::Vector4d& x0, const Eigen::Vector4d& g,
                                  double t0, const MotionLimits& limits) const;

 public:
  /// Throws InputError (at `where`) if `node` is not a DMP of kFormat.
  static Dmp from_yaml(const YAML::Node& node, const DmpParams& params,
                       const SourceLocation& where);
};

/// `sample` without its pauses (DmpParams::pause_speed, pause_s): the frames
/// of each pause but its first are left out, so the time runs only while the
/// hand or the fingers move. The first and last frames stay.
MotionSample without_pauses(const MotionSample& sample, const DmpParams& params);

/// The factor (>= 1) by which the waypoints' times must grow so that no
/// pair of them exceeds `limits` (speed, acceleration, aperture speed).
double time_scale(const std::vector<Waypoint>& points, const MotionLimits& limits);

}  // namespace ilbert::dmp
