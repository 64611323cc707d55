// k-NN as OpenCV's brute force finds it, through one matrix product per block
// of queries. |u - v|^2 = |u|^2 + |v|^2 - 2 u.v ranks the training rows
// almost as OpenCV's float sum of squared differences does; the rows near
// the k-th are then ranked by that very sum. Why that is exact: let e bound
// |product form - OpenCV's sum| for every row (about (dims + 2) * FLT_EPSILON
// * (|u|^2 + |v|^2), i.e. 1e-5 of the norms for 130 dimensions). k rows have a
// product-form distance <= kth, so OpenCV's k-th smallest sum is <= kth + e,
// and each of OpenCV's k nearest has a product-form distance <= kth + 2e. The
// candidates are every row within kth + tolerance, tolerance >= 2e.
#include "opencv_ml_window/knn.hpp"

#include <algorithm>
#include <utility>

namespace ilbert::segmentation {

namespace {

// OpenCV 4's brute-force KNearest sums four squared differences at a time, in
// float; this file is compiled without floating-point contraction, as OpenCV.
float opencv_distance(const float* u, const float* v, int d) {
  float s = 0;
  int i = 0;
  for (; i <= d - 4; i += 4) {
    const float t0 = u[i] - v[i], t1 = u[i + 1] - v[i + 1];
    const float t2 = u[i + 2] - v[i + 2], t3 = u[i + 3] - v[i + 3];
    s += t0 * t0 + t1 * t1 + t2 * t2 + t3 * t3;
  }
  for (; i < d; ++i) {
    const float t = u[i] - v[i];
    s += t * t;
  }
  return s;
}

float squared_norm(const float* u, int d) {
  float s = 0;
  for (int i = 0; i < d; ++i) s += u[i] * u[i];
  return s;
}

// Relative to |u|^2 + max |v|^2: ten times the bound 2e above.
constexpr float kTolerance = 2e-4f;
constexpr int kBlock = 256;  // queries per matrix product

}  // namespace

NearestNeighbours::NearestNeighbours(const cv::Mat& samples) {
  CV_Assert(samples.type() == CV_32F);
  samples_ = samples.clone();  // continuous
  norm_.resize(static_cast<std::size_t>(samples_.rows));
  for (int j = 0; j < samples_.rows; ++j) {
    norm_[static_cast<std::size_t>(j)] = squared_norm(samples_.ptr<float>(j), samples_.cols);
    max_norm_ = std::max(max_norm_, norm_[static_cast<std::size_t>(j)]);
  }
}

Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> NearestNeighbours::find(
    const cv::Mat& queries, int k) const {
  CV_Assert(queries.type() == CV_32F && queries.cols == samples_.cols && k >= 1 &&
            k <= samples_.rows);
  const int n = queries.rows, rows = samples_.rows, d = samples_.cols;
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> out(n, k);
  std::vector<float> approx(static_cast<std::size_t>(rows)), sorted;
  std::vector<std::pair<float, int>> candidates;
  cv::Mat dots;
  for (int start = 0; start < n; start += kBlock) {
    const cv::Mat block = queries.rowRange(start, std::min(n, start + kBlock));
    cv::gemm(block, samples_, 1.0, cv::noArray(), 0.0, dots, cv::GEMM_2_T);  // block x rows
    for (int r = 0; r < block.rows; ++r) {
      const float* u = block.ptr<float>(r);
      const float un = squared_norm(u, d);
      const float* dot = dots.ptr<float>(r);
      for (int j = 0; j < rows; ++j)
        approx[static_cast<std::size_t>(j)] = un + norm_[static_cast<std::size_t>(j)] - 2 * dot[j];
      sorted = approx;
      std::nth_element(sorted.begin(), sorted.begin() + (k - 1), sorted.end());
      const float limit = sorted[static_cast<std::size_t>(k - 1)] + kTolerance * (un + max_norm_);
      candidates.clear();
      for (int j = 0; j < rows; ++j)
        if (approx[static_cast<std::size_t>(j)] <= limit)
          candidates.emplace_back(opencv_distance(u, samples_.ptr<float>(j), d), j);
      // By distance, then by row: OpenCV keeps the earlier row on a tie.
      std::partial_sort(candidates.begin(), candidates.begin() + k, candidates.end());
      for (int c = 0; c < k; ++c)
        out(start + r, c) = candidates[static_cast<std::size_t>(c)].second;
    }
  }
  return out;
}

}  // namespace ilbert::segmentation
