// What results.md and the plots of `eval study` report: the counts and means
// computed from the per-participant data (report.cpp, plots.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "aims.hpp"
#include "ilbert/study.hpp"

namespace ilbert::study_report {

template <class F>
int count(const StudyResults& r, F pred) {
  return static_cast<int>(std::count_if(r.rows.begin(), r.rows.end(), pred));
}

/// The participant's own tree ran (built from the classifier's labels), not
/// the fallback.
inline bool own_tree(const ParticipantResult& p) { return p.model_used == "classifier"; }

/// Table 4's means per participant: over the participants whose own tree ran
/// (the paper excludes the fallback tree's runs), or over all who ran. pre
/// and post count every range change (asked, followed, propagated); retries
/// the actions run again.
struct ChangeMeans {
  int n = 0;
  double pre[2] = {0, 0}, post[2] = {0, 0}, followed[2] = {0, 0}, propagated[2] = {0, 0},
         retries[2] = {0, 0};
  double total(int k) const { return pre[k] + post[k] + retries[k]; }
};

inline ChangeMeans change_means(const StudyResults& r, bool own_only) {
  ChangeMeans m;
  for (const auto& p : r.rows) {
    if (!p.first.ran || (own_only && !own_tree(p))) continue;
    ++m.n;
    int k = 0;
    for (const StudyRunResult* run : {&p.first, &p.second}) {
      m.pre[k] += run->pre;
      m.post[k] += run->post;
      m.followed[k] += run->followed;
      m.propagated[k] += run->propagated;
      m.retries[k] += run->retries;
      ++k;
    }
  }
  if (m.n)
    for (double* v : {m.pre, m.post, m.followed, m.propagated, m.retries})
      for (int k = 0; k < 2; ++k) v[k] /= m.n;
  return m;
}

/// Figure 7A's counts.
struct Figure7 {
  int seg_argmax = 0, seg_decoded = 0;  // every demonstration's sequence exact
  int bt_classifier_built = 0, bt_classifier_lenient = 0, bt_classifier_same = 0;
  int bt_true = 0, bt_true_lenient = 0;
  int own = 0, first_own = 0, second_own = 0;  // the participant's own tree ran; done
  int fallback = 0, first_fallback = 0;
  int first = 0, second = 0;  // done, every tree
};

inline Figure7 figure7(const StudyResults& r) {
  Figure7 f;
  for (const auto& p : r.rows) {
    f.seg_argmax += p.demos > 0 && p.demos_exact_argmax == p.demos;
    f.seg_decoded += p.demos > 0 && p.demos_exact_decoded == p.demos;
    f.bt_classifier_built += p.bt_classifier_built;
    f.bt_classifier_lenient += p.bt_classifier_lenient;
    f.bt_classifier_same += p.bt_classifier;
    f.bt_true += p.bt_true;
    f.bt_true_lenient += p.bt_true_lenient;
    const bool done2 = p.first.success && p.second.success;
    if (own_tree(p)) {
      ++f.own;
      f.first_own += p.first.success;
      f.second_own += done2;
    } else if (p.model_used == "fallback") {
      ++f.fallback;
      f.first_fallback += p.first.success;
    }
    f.first += p.first.success;
    f.second += done2;
  }
  return f;
}

/// Figure 10 and 11: trials done of trials run. Figure 10's `ran` counts the
/// trials that reached the disturbance (the paper's figure), of `trials`, of
/// which `handled` found a start the refined tree does the task from.
struct Trials {
  int ran = 0, done = 0, grown = 0, changes = 0;
  int trials = 0, handled = 0;
};

inline Trials reactivity(const StudyResults& r) {
  Trials t;
  for (const auto& p : r.rows)
    for (const auto& trial : p.reactivity) {
      ++t.trials;
      t.handled += trial.handled;
      t.ran += trial.reached;
      t.done += trial.reached && trial.done;
    }
  return t;
}

inline Trials extension(const StudyResults& r) {
  Trials t;
  for (const auto& p : r.rows)
    if (p.extension.ran) {
      ++t.ran;
      t.done += p.extension.success;
      t.grown += p.extension.grown > 0;
      t.changes += p.extension.total();
    }
  return t;
}

/// The paper's figures (`study.paper`): a count of Figure 7A as "k/N", a
/// change per participant; empty where the block gives none.
inline std::string paper_count(const StudyReference& ref, const std::string& step) {
  auto it = ref.figure7a.find(step);
  if (it == ref.figure7a.end()) return "";
  return std::to_string(it->second) + "/" + std::to_string(ref.participants);
}

inline std::optional<double> paper_change(const StudyReference& ref, const std::string& key) {
  auto it = ref.changes.find(key);
  if (it == ref.changes.end()) return std::nullopt;
  return it->second;
}

/// The sum of the paper's changes `a` and `b` (both given), else none.
inline std::optional<double> paper_changes(const StudyReference& ref, const std::string& a,
                                           const std::string& b) {
  const auto x = paper_change(ref, a), y = paper_change(ref, b);
  if (!x || !y) return std::nullopt;
  return *x + *y;
}

/// An aim of 20 participants scaled to `n`, rounded up.
inline int scaled_aim(int aim, int n) {
  return static_cast<int>(std::ceil(aim * n / static_cast<double>(study_aims::kParticipants)));
}

}  // namespace ilbert::study_report
