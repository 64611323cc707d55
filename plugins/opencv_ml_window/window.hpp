// Classifier input of the paper's segmenter (§3.1, §4.3.1): every frame is
// described by the classifier features of the frames around it, a rolling
// window of `before` frames before and `after` frames after.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "ilbert/segment.hpp"

namespace ilbert::segmentation {

struct WindowSpec {
  int before = 5;  // paper §4.3.1: five frames before
  int after = 5;   // and five after
  int width() const { return before + after + 1; }
};

/// Per-feature z-scoring fitted on the training frames (NaN ignored). SVMs,
/// k-NN and the networks compare features of different units (metres, m/s).
struct Standardizer {
  Eigen::VectorXd mean;
  Eigen::VectorXd scale;  // standard deviation, 1 where a feature is constant

  /// Fits over the rows of every matrix (frames x K, NaN = missing).
  static Standardizer fit(const std::vector<const Eigen::MatrixXd*>& series);
  /// (values - mean) / scale, then missing values filled: the last valid
  /// value before, else the first after, else 0 (the training mean).
  Eigen::MatrixXf apply(const Eigen::MatrixXd& values) const;
};

/// frames x (K * width) CV_32F: row t holds frames t-before .. t+after (in
/// that order, each K columns), indices clamped to the recording.
cv::Mat window_matrix(const Eigen::MatrixXf& standardized, const WindowSpec& window);

/// Per-frame class index: the segment's action's index in `classes`, frames
/// no segment covers get `idle`. Throws InputError (naming `source`) for an
/// action not in `classes` or a segment outside [0, frames).
std::vector<int> frame_labels(const Segmentation& segments, int frames,
                              const std::vector<std::string>& classes, int idle,
                              const std::string& source);

/// Class balancing of the training set (paper §3.1, "balanced in advance"):
/// row indices with exactly `per_class` rows of every class present, drawn
/// without replacement from a larger class and with replacement (all rows,
/// then random repeats) from a smaller one. Deterministic in `seed`.
std::vector<int> balanced_rows(const std::vector<int>& labels, int classes, int per_class,
                               std::uint64_t seed);

}  // namespace ilbert::segmentation
