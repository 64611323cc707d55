// Exact k nearest neighbours by matrix products: the neighbours OpenCV's
// brute-force KNearest finds (same squared distances, same order, the
// earlier training row first on a tie), in a fraction of its time.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

namespace ilbert::segmentation {

class NearestNeighbours {
 public:
  NearestNeighbours() = default;
  /// `samples`: rows x dims CV_32F, the training rows.
  explicit NearestNeighbours(const cv::Mat& samples);

  int rows() const { return samples_.rows; }

  /// queries.rows x k training row indices, nearest first; k <= rows().
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> find(const cv::Mat& queries,
                                                                           int k) const;

 private:
  cv::Mat samples_;          // rows x dims CV_32F, continuous
  std::vector<float> norm_;  // squared norm per row
  float max_norm_ = 0;
};

}  // namespace ilbert::segmentation
