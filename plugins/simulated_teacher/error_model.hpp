// The simulated user's errors (docs/refinement.md, "A user who can be
// wrong"): each rate is a number or a [lo, hi] range from which a
// participant draws theirs from the teacher's seed, so a study makes each
// simulated participant different by seed alone.
#pragma once

#include <yaml-cpp/yaml.h>

#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "ilbert/error.hpp"
#include "settings.hpp"

namespace ilbert::simteacher {

class ErrorModel {
 public:
  ErrorModel() = default;
  ErrorModel(const Settings& params, std::uint64_t seed, const SourceLocation& where) {
    // The participant's rates come from their own stream, in a fixed order,
    // so adding a slip to the dialogue never changes who the participant is.
    std::mt19937_64 who(seed * 0x9E3779B97F4A7C15ULL + 1);
    confusion_rate = rate(*params.confusion_rate, "confusion_rate", who, where);
    wrong_success_rate = rate(*params.wrong_success_rate, "wrong_success_rate", who, where);
    late_rate = rate(*params.late_rate, "late_rate", who, where);
    info_rate = rate(*params.info_rate, "info_rate", who, where);
    notice_rate = rate(*params.notice_rate, "notice_rate", who, where);
    const auto& late = params.late_s;
    if (late[0] > late[1])
      throw InputError(where, "simulated_teacher: late_s is [lo, hi] with lo <= hi");
    late_s = {late[0], late[1]};
    for (const auto& pair : params.confusion_pairs) {
      if (pair.size() != 2)
        throw InputError(where, "simulated_teacher: confusion_pairs items are [a, b]");
      pairs.emplace_back(pair[0], pair[1]);
    }
    rng_.seed(seed);
  }

  double confusion_rate = 0, wrong_success_rate = 0, late_rate = 0, info_rate = 0, notice_rate = 0;
  std::pair<double, double> late_s{0, 0};
  std::vector<std::pair<std::string, std::string>> pairs;

  /// True with probability p (one draw of the dialogue's stream).
  bool draw(double p) {
    if (p <= 0) return false;
    return std::uniform_real_distribution<double>(0, 1)(rng_) < p;
  }

  /// With probability confusion_rate the user takes one action of a
  /// confusion pair for the other.
  std::string believed(const std::string& truth) {
    if (careful_about(truth) || !draw(confusion_rate)) return truth;
    for (const auto& [x, y] : pairs) {
      if (truth == x) return y;
      if (truth == y) return x;
    }
    return truth;
  }

  /// Seconds this answer takes: 0, or with probability late_rate a time in late_s.
  double delay() {
    if (!draw(late_rate)) return 0;
    return std::uniform_real_distribution<double>(late_s.first, late_s.second)(rng_);
  }

  /// The user noticed a slip about `action`: from now on they answer about
  /// it with care (no mix-up, no wrong "it succeeded").
  void learned(const std::string& action) {
    careful_.insert(action);
    for (const auto& [x, y] : pairs)  // a mix-up noticed: both of its actions
      if (x == action || y == action) careful_.insert({x, y});
  }
  bool careful_about(const std::string& action) const { return careful_.count(action) > 0; }

 private:
  static double rate(const YAML::Node& n, const char* key, std::mt19937_64& who,
                     const SourceLocation& where) {
    if (!n.IsSequence()) return n.as<double>();
    const double lo = n[0].as<double>(), hi = n[1].as<double>();
    if (lo > hi)
      throw InputError(
          where, std::string("simulated_teacher: ") + key + " is a rate or [lo, hi] with lo <= hi");
    return std::uniform_real_distribution<double>(lo, hi)(who);
  }

  std::mt19937_64 rng_{1};
  std::set<std::string> careful_;
};

}  // namespace ilbert::simteacher
