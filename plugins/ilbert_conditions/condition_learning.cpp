// Algorithm 1 of the paper (§3.2.1). See docs/algorithms.md for the choices.
#include "ilbert_conditions/condition_learning.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>
#include <tuple>

#include "ilbert/error.hpp"

namespace ilbert::conditions {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool same_name_ci(const std::string& a, const std::string& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

}  // namespace

// PreFeatures::HandAndConsistent: a hand-to-object distance whose start
// values lie within this fraction of its value range above its least value
// over the demonstrations is the hand at the object.
constexpr double kContactBand = 0.1;
// ... and its least value at most this many times the least value of any
// hand-to-object distance (the object the hand grasps, not one it passes).
constexpr double kContactRatio = 2.0;

// The least value of column f over the demonstrations plus kContactBand of
// its value range (+inf if f is never measured).
static double contact_bound(const std::vector<Demonstration>& demos, int f) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& d : demos)
    for (int r = 0; r < d.features.frames(); ++r)
      if (const double x = d.features.values(r, f); !std::isnan(x)) {
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
  return hi >= lo ? lo + kContactBand * (hi - lo) : lo;
}

ConditionLearning::ConditionLearning(LearnerParams params, std::vector<FeatureParams> features)
    : params_(std::move(params)), features_(std::move(features)) {
  if (params_.delta < 1) throw InputError("delta must be at least 1 frame");
  if (!(params_.percentile_low >= 0 && params_.percentile_low <= params_.percentile_high &&
        params_.percentile_high <= 100))
    throw InputError("percentiles must satisfy 0 <= low <= high <= 100");
  if (!(params_.scale_floor > 0)) throw InputError("scale_floor must be positive");
  if (!(params_.pre_spread >= 0)) throw InputError("pre_spread must be >= 0");
  if (!(params_.noise_margin >= 0)) throw InputError("noise_margin must be >= 0");
  if (!(params_.consistent_min_tau >= 0)) throw InputError("consistent_min_tau must be >= 0");
}

Range ConditionLearning::domain_for(const std::string& feature) const {
  for (const auto& f : features_)
    if (f.name == feature) return f.domain;
  return Range{};
}

double ConditionLearning::tau_for(const std::string& feature) const {
  for (const auto& f : features_)
    if (f.name == feature && f.tau) return *f.tau;
  for (const auto& e : params_.tau_exempt)
    if (e == feature) return 0.0;
  return params_.tau;
}

// A person who misses a grasp reaches again and grasps again: the missed
// grasp ends with the hand open, which is not what a grasp brings about, and
// pooled with the others it gives the grasp no post-condition on the
// fingers, or one the place then starts from with an open hand. An
// occurrence that its demonstration shows again later, with only actions
// shown before it in between (reach, grasp, reach, grasp), is such a failed
// attempt; it is left out of the conditions and the sequences. Two
// occurrences in a row are one action cut in two, not an attempt.
static std::vector<Demonstration> without_failed_attempts(const std::vector<Demonstration>& demos) {
  std::vector<Demonstration> out = demos;
  for (auto& d : out) {
    const Segmentation& s = d.segments;
    Segmentation kept;
    for (std::size_t i = 0; i < s.size(); ++i) {
      bool attempt = false;
      for (std::size_t j = i + 2; j < s.size() && s[i + 1].action != s[i].action; ++j) {
        if (s[j].action != s[i].action) continue;
        attempt = std::all_of(s.begin() + static_cast<long>(i) + 1,
                              s.begin() + static_cast<long>(j), [&](const Segment& between) {
                                return std::any_of(s.begin(), s.begin() + static_cast<long>(i),
                                                   [&](const Segment& earlier) {
                                                     return earlier.action == between.action;
                                                   });
                              });
        break;
      }
      if (!attempt) kept.push_back(s[i]);
    }
    d.segments = std::move(kept);
  }
  return out;
}

TaskModel ConditionLearning::learn(const std::vector<Demonstration>& shown) {
  const std::vector<Demonstration> demos = without_failed_attempts(shown);
  contacts_.clear();
  TaskModel first = learn_pass(demos);
  if (params_.pre_features != PreFeatures::HandAndConsistent || params_.pre_spread > 0)
    return first;
  // The hand touches what it comes closest to: an object it only passes
  // (the lid beside the trash, reached for the trash) it never comes as
  // close to as to the one it grasps; kContactRatio allows for objects of
  // other sizes (the wrist further from a box's centre than a cube's).
  const int K = static_cast<int>(first.features.size());
  std::vector<double> least(static_cast<std::size_t>(K), kInf);
  double closest = kInf;
  for (int f = 0; f < K; ++f) {
    if (!is_hand(f, first) || is_hand_only(f, first)) continue;
    for (const auto& d : demos)
      for (int r = 0; r < d.features.frames(); ++r)
        if (const double x = d.features.values(r, f); !std::isnan(x))
          least[static_cast<std::size_t>(f)] = std::min(least[static_cast<std::size_t>(f)], x);
    closest = std::min(closest, least[static_cast<std::size_t>(f)]);
  }
  for (const auto& a : first.actions)
    for (const auto& c : a.post)
      if (is_hand(c.feature, first) && !is_hand_only(c.feature, first) &&
          c.range.lo <= contact_bound(demos, c.feature) &&
          least[static_cast<std::size_t>(c.feature)] <= kContactRatio * std::max(closest, 0.0))
        contacts_.insert(c.feature);
  if (contacts_.empty()) return first;
  return learn_pass(demos);
}

TaskModel ConditionLearning::learn_pass(const std::vector<Demonstration>& demos) {
  if (demos.empty()) throw InputError("no demonstrations to learn conditions from");
  TaskModel model;
  model.features = demos.front().features.names;
  const int K = static_cast<int>(model.features.size());
  auto ignored = [&](const std::string& action) {
    return std::any_of(params_.ignore_actions.begin(), params_.ignore_actions.end(),
                       [&](const std::string& i) { return same_name_ci(i, action); });
  };
  auto valid_of = [&](int f) -> std::optional<Range> {
    for (const auto& fp : features_)
      if (fp.name == model.features[static_cast<std::size_t>(f)]) return fp.valid;
    return std::nullopt;
  };

  // Checks, the action set O (first appearance order) and the sequences.
  std::vector<std::string> actions;
  for (const auto& d : demos) {
    if (d.features.names != model.features)
      throw InputError(
          SourceLocation{d.id, 0, 0},
          "demonstration has other condition features than '" + demos.front().id + "'");
    std::vector<std::string> seq;
    for (const auto& s : d.segments) {
      if (s.first < 0 || s.last < s.first || s.last >= d.features.frames())
        throw InputError(SourceLocation{d.id, 0, 0},
                         "segment '" + s.action + "' [" + std::to_string(s.first) + ", " +
                             std::to_string(s.last) + "] is outside the " +
                             std::to_string(d.features.frames()) + " frames");
      if (ignored(s.action)) continue;
      if (seq.empty() || seq.back() != s.action) seq.push_back(s.action);
      if (std::find(actions.begin(), actions.end(), s.action) == actions.end())
        actions.push_back(s.action);
    }
    if (seq.empty())
      throw InputError(SourceLocation{d.id, 0, 0}, "demonstration shows no action of the task");
    model.sequences.push_back(std::move(seq));
  }

  // The value range of each feature over all demonstrations: the yardstick of
  // the start consistency that selects F_pre(a).
  std::vector<double> value_range(static_cast<std::size_t>(K), 0.0);
  std::vector<double> value_lo(static_cast<std::size_t>(K), 0.0);
  for (int f = 0; f < K; ++f) {
    double lo = kInf, hi = -kInf;
    for (const auto& d : demos)
      for (int r = 0; r < d.features.frames(); ++r)
        if (const double x = d.features.values(r, f); !std::isnan(x)) {
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
    value_range[static_cast<std::size_t>(f)] = hi > lo ? hi - lo : 0.0;
    value_lo[static_cast<std::size_t>(f)] = hi >= lo ? lo : 0.0;
  }

  noise_.assign(static_cast<std::size_t>(K), 0.0);
  for (int f = 0; f < K; ++f) noise_[static_cast<std::size_t>(f)] = measured_noise(demos, f);

  report_.clear();
  warnings_.clear();
  for (const Group& group : groups(actions, model.features)) {
    const auto member = [&](const std::string& action) {
      const auto it = std::find(group.actions.begin(), group.actions.end(), action);
      return it == group.actions.end() ? -1 : static_cast<int>(it - group.actions.begin());
    };
    std::vector<ActionModel> bound(group.actions.size());
    for (std::size_t b = 0; b < bound.size(); ++b) bound[b].name = group.actions[b];
    ActionReport rep;
    rep.action = group.name;
    for (const auto& d : demos)
      for (const auto& s : d.segments) rep.occurrences += member(s.action) >= 0 ? 1 : 0;
    for (const Slot& slot : group.slots) {
      // The slot's column in an occurrence is the one of that occurrence's
      // binding: pick(object=cube_b) reads dis_hand_cube_b.
      const int f0 = slot.columns.front();
      std::vector<Occurrence> raw;
      std::vector<std::vector<Occurrence>> raw_of(group.actions.size());  // per binding
      for (const auto& d : demos)
        for (const auto& s : d.segments) {
          const int b = member(s.action);
          if (b < 0) continue;
          const int f = slot.columns[static_cast<std::size_t>(b)];
          Occurrence o;
          o.reserve(static_cast<std::size_t>(s.last - s.first + 1));
          for (int r = s.first; r <= s.last; ++r) o.push_back(d.features.values(r, f));
          raw_of[static_cast<std::size_t>(b)].push_back(o);
          raw.push_back(std::move(o));
        }
      const auto occ =
          remove_outliers(raw, valid_of(f0), params_.percentile_low, params_.percentile_high);
      // Normalisation for m1 and m3: the value range R of f over this
      // action's occurrences (eq. 4's max - min), at least scale_floor, so
      // a change counts relative to how far the feature moves in this
      // action, and sensor noise (R tiny) stays far below the thresholds.
      double lo = kInf, hi = -kInf;
      for (const auto& o : occ)
        for (double x : o) {
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
      const double sc = std::max(hi > lo ? hi - lo : 0.0, params_.scale_floor);
      FeatureReport fr;
      fr.feature = slot.name;
      for (const auto& o : occ) fr.values += static_cast<int>(o.size());
      fr.metrics = Metrics{metric_m1(occ, sc),
                           metric_m2(occ, params_.m2_threshold, params_.m2_range_fraction),
                           metric_m3(occ, sc)};
      fr.paper = paper_relevant(fr.metrics, params_);
      // The start/end clusters on the measured values before the percentile
      // cut: the cut removes a monotone change's extremes, which are its
      // start and end (a block landing within a few frames of a release
      // then looks like no change). The delta-frame means are robust.
      const auto measured = remove_outliers(raw, valid_of(f0), 0.0, 100.0);
      fr.consistent =
          consistent_change(
              measured, params_.delta, sc,
              std::max(params_.consistent_min_change,
                       params_.consistent_min_tau *
                           tau_for(model.features[static_cast<std::size_t>(f0)]) / sc)) &&
          fr.metrics.m3 < params_.m3_max;
      // A feature every binding reads in the same column (the finger
      // distance) changes to each binding's own value: the hand closes onto
      // the cube's width, the ball's, the can's. Pooled, one binding's end
      // (a wide object held) lies among another's starts, and within one
      // binding a hand opened only a little beyond the object in one
      // demonstration starts below where a wider-opened one ended: start and
      // end values overlap and the grasp would get no post-condition. So the
      // change also counts when every occurrence of every binding moves the
      // feature the same way, each by more than the tracking noise (3 noise
      // deviations) and the consistent change's minimum.
      const bool role_free =
          std::all_of(slot.columns.begin(), slot.columns.end(), [&](int c) { return c == f0; });
      if (!fr.consistent && role_free && group.actions.size() > 1 &&
          params_.relevance == Relevance::PaperOrConsistent && fr.metrics.m3 < params_.m3_max) {
        const double least =
            std::max(params_.consistent_min_change * sc, 3 * noise_[static_cast<std::size_t>(f0)]);
        const auto d = static_cast<std::size_t>(std::max(params_.delta, 1));
        int shown = 0, up = 0, down = 0, occurrences = 0;
        for (const auto& ob : raw_of) {
          if (ob.empty()) continue;
          ++shown;
          for (const auto& o : remove_outliers(ob, valid_of(f0), 0.0, 100.0)) {
            if (o.size() < 2 * d) continue;
            ++occurrences;
            const double change =
                (std::accumulate(o.end() - static_cast<long>(d), o.end(), 0.0) -
                 std::accumulate(o.begin(), o.begin() + static_cast<long>(d), 0.0)) /
                static_cast<double>(d);
            if (change > least) ++up;
            if (change < -least) ++down;
          }
        }
        fr.consistent = shown > 1 && occurrences > 1 && (up == occurrences || down == occurrences);
      }
      fr.relevant =
          fr.paper || (params_.relevance == Relevance::PaperOrConsistent && fr.consistent);
      std::optional<Range> start_cluster;
      std::vector<double> blo(group.actions.size(), kInf), bhi(group.actions.size(), -kInf);
      if (params_.pre_features == PreFeatures::Consistent ||
          (params_.pre_features == PreFeatures::HandAndConsistent && !is_hand_only(f0, model))) {
        // f is a pre-condition of a when a's occurrences start with f in
        // agreement: a feature of an object the action does not touch, or
        // one the action brings to its post-condition from wherever the
        // object was put, would only constrain the tree to the demonstrated
        // placements.
        // Per binding (a skill's bindings may differ, e.g. in the object's
        // width between the fingers), agreement within the learner's own
        // resolution, tau(f) (or pre_spread).
        const double tau = tau_for(model.features[static_cast<std::size_t>(f0)]);
        const double spread = params_.pre_spread > 0 ? params_.pre_spread
                              : tau > 0              ? tau
                                                     : 0.1 * params_.scale_floor;

        for (const auto& d : demos)
          for (const auto& s : d.segments) {
            const int b = member(s.action);
            if (b < 0) continue;
            const double x = edge_mean(d.features, slot.columns[static_cast<std::size_t>(b)],
                                       s.first, s.last, params_.delta, false);
            if (std::isnan(x)) continue;
            blo[static_cast<std::size_t>(b)] = std::min(blo[static_cast<std::size_t>(b)], x);
            bhi[static_cast<std::size_t>(b)] = std::max(bhi[static_cast<std::size_t>(b)], x);
          }
        fr.in_pre = false;
        Range cluster{kInf, -kInf};
        bool agree = true;
        for (std::size_t b = 0; b < blo.size(); ++b) {
          if (bhi[b] < blo[b]) continue;  // binding not shown
          fr.in_pre = true;
          agree = agree && bhi[b] - blo[b] <= spread;
          cluster = hull(cluster, Range{blo[b], bhi[b]});
        }
        // The hand at the object: a person's hand stops a few centimetres
        // apart from one grasp to the next (beyond tau), but always next to
        // the object (about to grasp it, holding it): every start value in
        // the lowest tenth of the values the hand-to-object distance takes
        // over the demonstrations is a contact, not a placement, and a
        // pre-condition (without it a place runs while another object is
        // held, a grasp without the reach before it).
        // Per binding, on its own column (pick(object=can) reads dis_hand_can).
        bool at_object = cluster.hi >= cluster.lo;
        for (std::size_t b = 0; at_object && b < blo.size(); ++b) {
          if (bhi[b] < blo[b]) continue;  // binding not shown
          const int col = slot.columns[b];
          const std::size_t c = static_cast<std::size_t>(col);
          at_object =
              contacts_.count(col) > 0 && bhi[b] <= value_lo[c] + kContactBand * value_range[c];
        }
        fr.in_pre = fr.in_pre && (agree || at_object);
        if (fr.in_pre) start_cluster = Range{cluster.lo - tau / 2, cluster.hi + tau / 2};
      }

      std::optional<Range> pre = pre_range(occ, params_.delta);
      std::optional<Range> post = fr.relevant ? post_range(occ, params_.delta) : std::nullopt;
      if (!pre) pre = post_range(occ, params_.delta);  // occurrences shorter than delta
      if (!pre) {  // never measured during this action: no condition
        fr.in_pre = false;
        rep.features.push_back(fr);
        continue;
      }
      const double tau = tau_for(model.features[static_cast<std::size_t>(f0)]);
      const Range domain = domain_for(model.features[static_cast<std::size_t>(f0)]);
      // eq. 7's ranges, then non-overlap and tau. The condition admits the
      // start values it was selected for (outlier removal cuts a move's start
      // values: they are its extreme), within tau/2.
      // The slot's noisiest column sets the margin of the pooled ranges.
      int noisiest = f0;
      for (int c : slot.columns)
        if (noise_[static_cast<std::size_t>(c)] > noise_[static_cast<std::size_t>(noisiest)])
          noisiest = c;
      const auto finish = [&](std::optional<Range> p, std::optional<Range> q,
                              const std::optional<Range>& cluster) {
        *p = with_margin(*p, noisiest, model);
        if (q) q = with_margin(*q, noisiest, model);
        if (cluster) *p = hull(*p, *cluster);
        if (q) fr.separated = separate(*p, *q) && fr.separated;
        const Range p_w = widen(*p, tau, q, domain);
        if (q) q = widen(*q, tau, p_w, domain);
        return std::pair(p_w, q);
      };
      const auto [pre_w, post_w] = finish(pre, post, start_cluster);
      // A feature declared without roles reads the same column for every
      // binding, but its values may be the binding's own (the fingers close
      // on each object's width): the bindings keep their own ranges when
      // those are apart (eq. 7's post if f is relevant, else its pre, as
      // measured). Where they overlap, they are one state seen
      // through noise (the open hand before each reach), and one pooled
      // range keeps the start states S(d) inside every binding's guard.
      std::vector<Range> pbs(bound.size(), pre_w);
      std::vector<std::optional<Range>> qbs(bound.size(), post_w);
      std::vector<Range> own;  // the shown bindings' eq. 7 ranges, for the test
      for (std::size_t b = 0; role_free && bound.size() > 1 && b < bound.size(); ++b) {
        if (raw_of[b].empty()) continue;
        const auto occ_b = remove_outliers(raw_of[b], valid_of(f0), params_.percentile_low,
                                           params_.percentile_high);
        std::optional<Range> p = pre_range(occ_b, params_.delta);
        std::optional<Range> q = fr.relevant ? post_range(occ_b, params_.delta) : std::nullopt;
        if (!p) p = post_range(occ_b, params_.delta);
        if (!p) continue;
        own.push_back(q ? *q : *p);
        std::optional<Range> cluster;
        if (start_cluster && bhi[b] >= blo[b]) cluster = Range{blo[b] - tau / 2, bhi[b] + tau / 2};
        std::tie(pbs[b], qbs[b]) = finish(p, fr.relevant ? q : std::nullopt, cluster);
      }
      bool apart = own.size() > 1;
      for (std::size_t i = 0; apart && i < own.size(); ++i)
        for (std::size_t j = i + 1; apart && j < own.size(); ++j) apart = !own[i].overlaps(own[j]);
      for (std::size_t b = 0; b < bound.size(); ++b) {
        const Range pb = apart ? pbs[b] : pre_w;
        const std::optional<Range> qb = apart ? qbs[b] : post_w;
        if (fr.in_pre) bound[b].pre.push_back(Condition{slot.columns[b], pb});
        if (qb) bound[b].post.push_back(Condition{slot.columns[b], *qb});
      }
      rep.features.push_back(fr);
    }
    const auto by_feature = [](const Condition& x, const Condition& y) {
      return x.feature < y.feature;
    };
    for (auto& am : bound) {
      std::sort(am.pre.begin(), am.pre.end(), by_feature);
      std::sort(am.post.begin(), am.post.end(), by_feature);
      model.actions.push_back(std::move(am));
    }
    report_.push_back(std::move(rep));
  }

  // S(d): the pre-condition of each demonstration's first action; G: the
  // post-condition of the last action of the first demonstration (Alg. 1).
  // S(d) first (the adjacency step starts each sequence from it), then again
  // with the first actions' pre-conditions as the adjacency step left them.
  for (int pass = 0; pass < 2; ++pass) {
    model.starts.clear();
    for (std::size_t v = 0; v < demos.size(); ++v) {
      const std::string& first = model.sequences[v].front();
      ConditionSet start = model.find_action(first)->pre;
      // pre_features: consistent leaves out of C_pre(first) what the
      // demonstrations start differently; S(d) still knows where d started:
      // the values of its first action's pre part (eq. 7), widened to tau.
      const auto seg = std::find_if(demos[v].segments.begin(), demos[v].segments.end(),
                                    [&](const Segment& s) { return s.action == first; });
      for (int f = 0; f < K && seg != demos[v].segments.end(); ++f) {
        if (find_condition(start, f)) continue;
        Occurrence o;
        for (int r = seg->first; r <= seg->last; ++r)
          if (const double x = demos[v].features.values(r, f); !std::isnan(x)) o.push_back(x);
        if (const auto r = pre_range({o}, params_.delta))
          start.push_back(
              Condition{f, widen(*r, tau_for(model.features[static_cast<std::size_t>(f)]), {},
                                 domain_for(model.features[static_cast<std::size_t>(f)]))});
      }
      std::sort(start.begin(), start.end(),
                [](const Condition& x, const Condition& y) { return x.feature < y.feature; });
      model.starts.push_back(std::move(start));
    }
    if (pass == 0) adapt_adjacent(model);
  }
  learn_goal(demos, model);
  check_goal_at_start(demos, model);
  check_replays(demos, model);
  return model;
}

void ConditionLearning::set_roles(std::vector<SkillBinding> actions,
                                  std::vector<FeatureMember> features) {
  skills_ = std::move(actions);
  members_ = std::move(features);
}

std::vector<ConditionLearning::Group> ConditionLearning::groups(
    const std::vector<std::string>& shown, const std::vector<std::string>& features) const {
  // One group per skill (all its declared bindings, learned as one model) or
  // per plain action, in the order the demonstrations first show them.
  const auto skill_of = [&](const std::string& action) -> const SkillBinding* {
    for (const auto& s : skills_)
      if (s.action == action) return &s;
    return nullptr;
  };
  const auto member_of = [&](const std::string& feature) -> const FeatureMember* {
    for (const auto& m : members_)
      if (m.feature == feature) return &m;
    return nullptr;
  };
  std::vector<Group> out;
  for (const auto& action : shown) {
    const SkillBinding* sk = skill_of(action);
    const std::string name = sk ? sk->skill : action;
    if (std::any_of(out.begin(), out.end(), [&](const Group& g) { return g.name == name; }))
      continue;
    Group g;
    g.name = name;
    std::vector<RoleBinding> bindings;
    if (sk) {
      for (const auto& s : skills_)
        if (s.skill == sk->skill) {
          g.actions.push_back(s.action);
          bindings.push_back(s.binding);
        }
    } else {
      g.actions.push_back(action);
      bindings.emplace_back();
    }
    const int K = static_cast<int>(features.size());
    std::vector<std::string> families;
    for (int f = 0; f < K; ++f) {
      const FeatureMember* m = member_of(features[static_cast<std::size_t>(f)]);
      if (!sk || !m) {
        // A plain action reads every column as declared; a skill the
        // features declared without roles.
        if (!sk || !m)
          g.slots.push_back(
              Slot{features[static_cast<std::size_t>(f)], std::vector<int>(g.actions.size(), f)});
        continue;
      }
      if (std::find(families.begin(), families.end(), m->family) != families.end()) continue;
      families.push_back(m->family);
      // A family over roles of the skill: per binding, the member whose
      // values are the binding's. Other families name objects the skill's
      // binding does not: they are no condition of it.
      Slot slot{m->family, {}};
      for (const RoleBinding& b : bindings) {
        int column = -1;
        for (int c = 0; c < K && column < 0; ++c) {
          const FeatureMember* o = member_of(features[static_cast<std::size_t>(c)]);
          if (!o || o->family != m->family) continue;
          const bool match = std::all_of(o->binding.begin(), o->binding.end(), [&](const auto& rv) {
            return std::find(b.begin(), b.end(), rv) != b.end();
          });
          if (match) column = c;
        }
        if (column < 0) break;
        slot.columns.push_back(column);
      }
      if (slot.columns.size() == g.actions.size()) g.slots.push_back(std::move(slot));
    }
    out.push_back(std::move(g));
  }
  return out;
}

bool ConditionLearning::is_hand(int feature, const TaskModel& model) const {
  for (const auto& fp : features_)
    if (fp.name == model.features[static_cast<std::size_t>(feature)]) return fp.hand;
  return false;
}

bool ConditionLearning::is_hand_only(int feature, const TaskModel& model) const {
  for (const auto& fp : features_)
    if (fp.name == model.features[static_cast<std::size_t>(feature)]) return fp.hand_only;
  return false;
}

void ConditionLearning::adapt_adjacent(TaskModel& model) const {
  const int K = static_cast<int>(model.features.size());
  for (const auto& seq : model.sequences) {
    // What f was last known to be along the sequence: an action without a
    // condition on f (pre_features: consistent) passes it on unchanged.
    std::vector<std::optional<Range>> known(static_cast<std::size_t>(K));
    const std::size_t v = static_cast<std::size_t>(&seq - model.sequences.data());
    if (v < model.starts.size())
      for (const Condition& c : model.starts[v])
        known[static_cast<std::size_t>(c.feature)] = c.range;
    else if (const ActionModel* first = seq.empty() ? nullptr : model.find_action(seq.front()))
      for (const Condition& c : first->pre) known[static_cast<std::size_t>(c.feature)] = c.range;
    for (std::size_t n = 0; n + 1 < seq.size(); ++n) {
      const ActionModel* a = model.find_action(seq[n]);
      ActionModel* next = model.find_action(seq[n + 1]);
      if (!a || !next) continue;
      for (int f = 0; f < K; ++f) {
        auto& was = known[static_cast<std::size_t>(f)];
        // What f can be once a has run: its post if a changes f, else its
        // pre, else what it was before a.
        const Condition* source = find_condition(a->post, f);
        if (!source) source = find_condition(a->pre, f);
        const std::optional<Range> after = source ? std::optional<Range>(source->range) : was;
        was = after;
        if (a == next || !after) continue;
        if (params_.adapt_scope == AdaptScope::NextPost && !find_condition(next->post, f)) continue;
        if (Condition* target = find_condition(next->pre, f))
          target->range = hull(target->range, *after);
        else if (params_.adapt_scope == AdaptScope::AllFeatures &&
                 (params_.pre_features == PreFeatures::All ||
                  (params_.pre_features == PreFeatures::HandAndConsistent &&
                   is_hand_only(f, model))))
          next->pre.push_back(Condition{f, *after});
      }
      std::sort(next->pre.begin(), next->pre.end(),
                [](const Condition& x, const Condition& y) { return x.feature < y.feature; });
    }
  }
}

}  // namespace ilbert::conditions
