// Computing the pipeline's features from poses: PoseTrack -> FeatureSeries.
// The FCL-backed kinds (clearance, contact, containment) use the world's shapes.
#pragma once

#include <memory>
#include <vector>

#include "ilbert/feature_series.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/world.hpp"

namespace ilbert {

/// A compiled feature set: operands resolved to entity indices of a given
/// entity order, shapes prepared for FCL once. Reusable and cheap per frame.
class FeatureComputer {
 public:
  /// `features`: the subset to compute, in output order. `entities`: the
  /// entity order of the poses that will be passed in. Throws InputError if
  /// an operand is not among `entities` or an FCL kind has no shape in `world`.
  FeatureComputer(std::vector<FeatureSpec> features, std::vector<std::string> entities,
                  const World* world);
  ~FeatureComputer();
  FeatureComputer(FeatureComputer&&) noexcept;
  FeatureComputer& operator=(FeatureComputer&&) noexcept;

  const std::vector<std::string>& names() const { return names_; }
  int size() const { return static_cast<int>(names_.size()); }

  /// Features of a whole track, with clamping and per-feature moving average.
  FeatureSeries compute(const PoseTrack& track) const;

  /// Raw features of one instant into out[0..size). velocity needs the
  /// previous poses (`previous`, may be null: velocity 0) and `dt` seconds.
  /// No smoothing here: a backend reports filtered state already.
  void compute_frame(const std::vector<Pose>& poses, const std::vector<Pose>* previous, double dt,
                     double* out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<std::string> names_;
};

/// Helper: the condition (or classifier) feature specs of a pipeline.
std::vector<FeatureSpec> condition_feature_specs(const Pipeline& p);
std::vector<FeatureSpec> classifier_feature_specs(const Pipeline& p);

/// The values a feature of this kind can take: distance, distance_xy,
/// velocity and clearance >= 0; contact and containment in [0, 1];
/// distance_z any sign; each intersected with the spec's clamp. A learned or
/// widened range never needs to leave it. Throws InputError on an unknown kind.
Range feature_domain(const FeatureSpec& spec);
/// The same, bounded by what `world` (may be null) makes plausible: no
/// distance or clearance beyond its workspace's diagonal (distance_xy: the
/// diagonal of its footprint; distance_z: +- its height). Refinement and the
/// rehearsal never widen a range beyond it: a pose 25 m away is a fault, not
/// a new range.
Range feature_domain(const FeatureSpec& spec, const World* world);

/// Moving average over `window` frames (centred, shrinking at the ends,
/// ignoring NaN). In place over each column.
void moving_average(Eigen::MatrixXd& values, int window);

}  // namespace ilbert
