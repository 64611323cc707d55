// The condition / classifier features over time: frames x K, one column per
// feature declared in the pipeline.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ilbert {

struct FeatureSeries {
  double fps = 30.0;
  std::vector<std::string> names;  // K feature names, pipeline order
  Eigen::MatrixXd values;          // frames x K; NaN where an operand was missing

  int frames() const { return static_cast<int>(values.rows()); }
  int features() const { return static_cast<int>(values.cols()); }
  int index(const std::string& name) const;  // -1 if absent
};

}  // namespace ilbert
