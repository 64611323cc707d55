// Rolling window, z-scoring, labels and class balancing.
#include "opencv_ml_window/window.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "ilbert/error.hpp"

namespace ilbert::segmentation {

Standardizer Standardizer::fit(const std::vector<const Eigen::MatrixXd*>& series) {
  const long k = series.empty() ? 0 : series.front()->cols();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(k), sq = Eigen::VectorXd::Zero(k);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(k);
  for (const auto* m : series)
    for (long r = 0; r < m->rows(); ++r)
      for (long c = 0; c < k; ++c) {
        const double v = (*m)(r, c);
        if (std::isnan(v)) continue;
        sum[c] += v;
        sq[c] += v * v;
        count[c] += 1;
      }
  Standardizer s;
  s.mean = Eigen::VectorXd::Zero(k);
  s.scale = Eigen::VectorXd::Ones(k);
  for (long c = 0; c < k; ++c) {
    if (count[c] == 0) continue;
    s.mean[c] = sum[c] / count[c];
    const double var = std::max(0.0, sq[c] / count[c] - s.mean[c] * s.mean[c]);
    if (var > 1e-18) s.scale[c] = std::sqrt(var);
  }
  return s;
}

Eigen::MatrixXf Standardizer::apply(const Eigen::MatrixXd& values) const {
  const long n = values.rows(), k = values.cols();
  Eigen::MatrixXf out(n, k);
  for (long c = 0; c < k; ++c) {
    // A tracking gap longer than the moving average stays NaN (docs/pipeline.md);
    // holding the last seen value is what a tracker predicting the pose would do.
    long first_valid = -1;
    for (long r = 0; r < n; ++r) {
      const double v = values(r, c);
      if (std::isnan(v)) {
        out(r, c) = std::numeric_limits<float>::quiet_NaN();
      } else {
        out(r, c) = static_cast<float>((v - mean[c]) / scale[c]);
        if (first_valid < 0) first_valid = r;
      }
    }
    const float head = first_valid < 0 ? 0.0f : out(first_valid, c);
    float last = head;
    for (long r = 0; r < n; ++r) {
      if (std::isnan(out(r, c)))
        out(r, c) = last;
      else
        last = out(r, c);
    }
  }
  return out;
}

cv::Mat window_matrix(const Eigen::MatrixXf& x, const WindowSpec& window) {
  const int n = static_cast<int>(x.rows()), k = static_cast<int>(x.cols());
  cv::Mat out(n, k * window.width(), CV_32F);
  for (int t = 0; t < n; ++t) {
    float* row = out.ptr<float>(t);
    for (int o = -window.before; o <= window.after; ++o) {
      const int src = std::clamp(t + o, 0, n - 1);
      for (int c = 0; c < k; ++c) *row++ = x(src, c);
    }
  }
  return out;
}

std::vector<int> frame_labels(const Segmentation& segments, int frames,
                              const std::vector<std::string>& classes, int idle,
                              const std::string& source) {
  std::vector<int> labels(frames, idle);
  for (const auto& s : segments) {
    auto it = std::find(classes.begin(), classes.end(), s.action);
    if (it == classes.end())
      throw InputError(SourceLocation{source},
                       "label '" + s.action + "' is not a class of the segmenter");
    if (s.first < 0 || s.last >= frames || s.first > s.last)
      throw InputError(SourceLocation{source},
                       "segment " + s.action + " [" + std::to_string(s.first) + ", " +
                           std::to_string(s.last) + "] is outside the recording's " +
                           std::to_string(frames) + " frames");
    std::fill(labels.begin() + s.first, labels.begin() + s.last + 1,
              static_cast<int>(it - classes.begin()));
  }
  return labels;
}

std::vector<int> balanced_rows(const std::vector<int>& labels, int classes, int per_class,
                               std::uint64_t seed) {
  std::vector<std::vector<int>> by_class(classes);
  for (int r = 0; r < static_cast<int>(labels.size()); ++r) by_class.at(labels[r]).push_back(r);
  std::mt19937_64 rng(seed);
  std::vector<int> rows;
  for (auto& members : by_class) {
    if (members.empty()) continue;
    std::shuffle(members.begin(), members.end(), rng);
    const int n = static_cast<int>(members.size());
    for (int i = 0; i < std::min(n, per_class); ++i) rows.push_back(members[i]);
    std::uniform_int_distribution<int> pick(0, n - 1);
    for (int i = n; i < per_class; ++i) rows.push_back(members[pick(rng)]);
  }
  std::sort(rows.begin(), rows.end());
  return rows;
}

}  // namespace ilbert::segmentation
