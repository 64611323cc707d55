// Alg. 1's building blocks (§3.2.1): the relevance metrics, the ranges at
// an action's start and end, their separation and tau widening. The
// learning that uses them: condition_learning.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "ilbert/error.hpp"
#include "ilbert_conditions/condition_learning.hpp"  // the declarations

namespace ilbert::conditions {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

double percentile(std::vector<double> values, double p) {
  if (values.empty()) throw LogicError("percentile of no values");
  std::sort(values.begin(), values.end());
  const double rank = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(values.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(rank));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  const double t = rank - static_cast<double>(below);
  return values[below] + t * (values[above] - values[below]);
}

std::vector<Occurrence> remove_outliers(const std::vector<Occurrence>& occurrences,
                                        const std::optional<Range>& valid, double p_low,
                                        double p_high) {
  // Value constraints omega1(f), omega2(f) first, then the percentiles of
  // what is left (Alg. 1, "Remove outliers", inside the loop over a and f).
  std::vector<Occurrence> kept(occurrences.size());
  std::vector<double> pooled;
  for (std::size_t v = 0; v < occurrences.size(); ++v)
    for (double x : occurrences[v])
      if (!std::isnan(x) && (!valid || valid->contains(x))) {
        kept[v].push_back(x);
        pooled.push_back(x);
      }
  if (pooled.empty()) return kept;
  const double lo = percentile(pooled, p_low);
  const double hi = percentile(pooled, p_high);
  for (auto& occ : kept)
    occ.erase(std::remove_if(occ.begin(), occ.end(), [&](double x) { return x < lo || x > hi; }),
              occ.end());
  return kept;
}

double metric_m1(const std::vector<Occurrence>& occurrences, double scale) {
  double sum = 0;
  int n = 0;
  for (const auto& occ : occurrences) {
    if (occ.empty()) continue;
    sum += std::abs(occ.back() - occ.front());  // eq. 3
    ++n;
  }
  return n == 0 ? 0.0 : sum / n / scale;
}

double metric_m2(const std::vector<Occurrence>& occurrences, M2Threshold mode,
                 double range_fraction) {
  double lo = kInf, hi = -kInf, steps = 0;
  int used = 0;
  for (const auto& occ : occurrences) {
    for (double x : occ) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    if (occ.size() >= 3) {
      steps += static_cast<double>(occ.size() - 1);
      ++used;
    }
  }
  const double range = hi - lo;  // max_v max_j psi - min_v min_j psi (eq. 4)
  if (used == 0 || !(range > 0)) return 0.0;
  double threshold = 0;
  switch (mode) {
    case M2Threshold::MeanRate:
      threshold = range / (steps / used);
      break;
    case M2Threshold::RangeFraction:
      threshold = range_fraction * range;
      break;
    case M2Threshold::Literal:
      threshold = 1.0 / range;
      break;
  }
  double sum = 0;
  for (const auto& occ : occurrences) {
    if (occ.size() < 3) continue;
    int count = 0;
    for (std::size_t i = 1; i + 1 < occ.size(); ++i)
      if (std::abs((occ[i + 1] - occ[i - 1]) / 2.0) > threshold) ++count;  // K(a, f, v)
    // |K| as a fraction of the inner frames: the thresholds 0.2 / 0.8 of
    // eq. 6 only make sense for a fraction.
    sum += static_cast<double>(count) / static_cast<double>(occ.size() - 2);
  }
  return sum / used;
}

double metric_m3(const std::vector<Occurrence>& occurrences, double scale) {
  std::vector<double> ends;  // L(a, f) of eq. 5
  for (const auto& occ : occurrences)
    if (!occ.empty()) ends.push_back(occ.back() / scale);
  if (ends.empty()) return 0.0;
  const double mean = std::accumulate(ends.begin(), ends.end(), 0.0) / ends.size();
  double var = 0;
  for (double e : ends) var += (e - mean) * (e - mean);
  return var / ends.size();
}

bool paper_relevant(const Metrics& m, const LearnerParams& p) {
  return m.m1 > p.m1_min && m.m2 > p.m2_min && m.m2 < p.m2_max && m.m3 < p.m3_max;  // eq. 6
}

bool consistent_change(const std::vector<Occurrence>& occurrences, int delta, double scale,
                       double min_change) {
  // Abdo et al. (2013), paper §5.2: cluster the start and the end values of
  // the occurrences; a feature the action changes has the two clusters apart.
  std::vector<double> starts, ends;
  const auto d = static_cast<std::size_t>(std::max(delta, 1));
  for (const auto& occ : occurrences) {
    if (occ.size() < 2 * d) continue;
    starts.push_back(std::accumulate(occ.begin(), occ.begin() + d, 0.0) / d);
    ends.push_back(std::accumulate(occ.end() - d, occ.end(), 0.0) / d);
  }
  if (starts.empty()) return false;
  const auto [smin, smax] = std::minmax_element(starts.begin(), starts.end());
  const auto [emin, emax] = std::minmax_element(ends.begin(), ends.end());
  const bool apart = *emin > *smax || *emax < *smin;
  const double gap = std::abs(std::accumulate(ends.begin(), ends.end(), 0.0) / ends.size() -
                              std::accumulate(starts.begin(), starts.end(), 0.0) / starts.size());
  return apart && gap > min_change * scale;
}

std::optional<Range> pre_range(const std::vector<Occurrence>& occurrences, int delta) {
  // eq. 7, pre: psi_{0 : P_v - delta - 1}, i.e. everything but the last delta.
  Range r{kInf, -kInf};
  bool any = false;
  for (const auto& occ : occurrences) {
    const std::size_t n = occ.size() > static_cast<std::size_t>(delta) ? occ.size() - delta : 0;
    for (std::size_t i = 0; i < n; ++i) {
      r.lo = std::min(r.lo, occ[i]);
      r.hi = std::max(r.hi, occ[i]);
      any = true;
    }
  }
  return any ? std::optional<Range>(r) : std::nullopt;
}

std::optional<Range> post_range(const std::vector<Occurrence>& occurrences, int delta) {
  // eq. 7, post: the last delta values of every occurrence.
  Range r{kInf, -kInf};
  bool any = false;
  for (const auto& occ : occurrences) {
    const std::size_t first = occ.size() > static_cast<std::size_t>(delta) ? occ.size() - delta : 0;
    for (std::size_t i = first; i < occ.size(); ++i) {
      r.lo = std::min(r.lo, occ[i]);
      r.hi = std::max(r.hi, occ[i]);
      any = true;
    }
  }
  return any ? std::optional<Range>(r) : std::nullopt;
}

namespace {
// Cuts `r` to its larger part outside `keep`; false if nothing is outside.
bool cut_outside(Range& r, const Range& keep) {
  const double below = keep.lo > r.lo ? keep.lo - r.lo : -1;  // [r.lo, keep.lo)
  const double above = r.hi > keep.hi ? r.hi - keep.hi : -1;  // (keep.hi, r.hi]
  if (below < 0 && above < 0) return false;
  if (above >= below)
    r.lo = std::nextafter(keep.hi, kInf);
  else
    r.hi = std::nextafter(keep.lo, -kInf);
  return true;
}
}  // namespace

bool separate(Range& pre, Range& post) {
  if (!pre.overlaps(post)) return true;
  // The post-condition is what the action achieves: keep it and cut the
  // pre-condition back, unless the pre-condition lies inside it.
  if (cut_outside(pre, post)) return true;
  return cut_outside(post, pre);
}

Range widen(Range r, double tau, const std::optional<Range>& avoid, const Range& domain) {
  // A margin (noise, the start cluster's tau/2) never takes a range out of
  // the values its feature's kind can take (a distance is never negative).
  if (!(tau > 0) || r.width() >= tau)
    return Range{std::max(r.lo, std::min(domain.lo, r.hi)),
                 std::min(r.hi, std::max(domain.hi, r.lo))};
  const Range learned = r;
  if (avoid && avoid->lo > r.hi) {
    r.lo = r.hi - tau;  // the other range is above: grow downwards
  } else if (avoid && avoid->hi < r.lo) {
    r.hi = r.lo + tau;  // the other range is below: grow upwards
  } else {
    const double mid = 0.5 * (r.lo + r.hi);
    r.lo = mid - 0.5 * tau;
    r.hi = mid + 0.5 * tau;
  }
  // Back inside the domain, keeping the width where the other range allows.
  const bool apart = !avoid || !avoid->overlaps(learned);
  if (r.lo < domain.lo) {
    r.hi += domain.lo - r.lo;
    r.lo = domain.lo;
    if (apart && avoid && avoid->lo > learned.hi && r.hi >= avoid->lo) r.hi = learned.hi;
  } else if (r.hi > domain.hi) {
    r.lo -= r.hi - domain.hi;
    r.hi = domain.hi;
    if (apart && avoid && avoid->hi < learned.lo && r.lo <= avoid->hi) r.lo = learned.lo;
  }
  r.lo = std::max(r.lo, domain.lo);
  r.hi = std::min(r.hi, domain.hi);
  return r;
}

double edge_mean(const FeatureSeries& s, int f, int first, int last, int delta, bool at_end) {
  double sum = 0;
  int n = 0;
  for (int k = 0; k <= last - first && n < delta; ++k) {
    const double x = s.values(at_end ? last - k : first + k, f);
    if (std::isnan(x)) continue;
    sum += x;
    ++n;
  }
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace ilbert::conditions
