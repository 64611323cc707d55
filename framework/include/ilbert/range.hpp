// Continuous condition ranges (paper eq. 2).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace ilbert {

/// A closed interval [lo, hi] of one feature's values. A NaN value is never
/// inside a range: a missing measurement never satisfies a condition.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();

  bool contains(double v) const { return v >= lo && v <= hi; }
  double width() const { return hi - lo; }
  bool overlaps(const Range& o) const { return lo <= o.hi && o.lo <= hi; }
  bool operator==(const Range&) const = default;
};

/// The smallest range holding both `a` and `b`.
inline Range hull(const Range& a, const Range& b) {
  return Range{std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
}

/// One feature constrained to a range: a leaf RangeCondition of the tree.
/// `feature` indexes the pipeline's feature list (FeatureSeries columns).
struct Condition {
  int feature = -1;
  Range range;
  bool operator==(const Condition&) const = default;
};

/// A conjunction of conditions on distinct features (C_pre(a), C_post(a), S(d), G).
using ConditionSet = std::vector<Condition>;

/// The condition on `feature` in `set`, or nullptr.
const Condition* find_condition(const ConditionSet& set, int feature);
Condition* find_condition(ConditionSet& set, int feature);

/// True if every condition of `set` holds for the feature vector `values`.
bool holds(const ConditionSet& set, const double* values);

}  // namespace ilbert
