// The rehearsal (rehearsal.hpp, docs/algorithms.md "The rehearsal").
#include "ilbert/rehearsal.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "ilbert/bt_export.hpp"
#include "ilbert/features.hpp"
#include "ilbert/session.hpp"
#include "session/backend_runner.hpp"

namespace ilbert {

namespace {

// What the robot's replay of one demonstration showed for one action.
struct Sample {
  std::size_t demo = 0;
  std::vector<std::vector<double>> during;  // from its start to the primitive's end
  std::vector<double> end;                  // after the world settled
};

struct Replay {
  std::vector<std::vector<Sample>> per_action;                      // model action -> samples
  std::vector<std::pair<std::size_t, std::vector<double>>> finals;  // completed replays
};

bool below(const Range& a, const Range& b) { return a.hi < b.lo; }

// Widens `r` to hold `v` with Alg. 3's margin epsilon |v| beyond it, or
// `margin` of the new width where that is more (a value near 0), inside
// `domain`.
Range widened(const Range& r, double v, double epsilon, double margin, const Range& domain) {
  Range out{std::min(r.lo, v), std::max(r.hi, v)};
  const double beyond = std::max(epsilon * std::abs(v), margin * out.width());
  if (v < r.lo) out.lo = std::max(v - beyond, std::min(domain.lo, v));
  if (v > r.hi) out.hi = std::min(v + beyond, std::max(domain.hi, v));
  return out;
}

// Cuts `other` back so it no longer overlaps `kept` (it keeps its part on
// its own side); false if nothing of it would be left.
bool give_way(Range& other, const Range& kept, bool other_below) {
  if (!other.overlaps(kept)) return true;
  Range cut = other;
  if (other_below)
    cut.hi = std::nextafter(kept.lo, -INFINITY);
  else
    cut.lo = std::nextafter(kept.hi, INFINITY);
  if (cut.lo > cut.hi) return false;
  other = cut;
  return true;
}

}  // namespace

std::vector<std::string> intended_sequence(const std::vector<std::string>& shown) {
  std::vector<std::string> out;
  for (const auto& a : shown) {
    const auto again = std::find(out.begin(), out.end(), a);
    if (again != out.end())
      out.erase(again + 1, out.end());
    else
      out.push_back(a);
  }
  return out;
}

namespace {

class Rehearsal {
 public:
  Rehearsal(TaskModel& model, const std::vector<Demonstration>& demos, const Pipeline& pipeline,
            const World* world, Backend& backend, const RehearsalOptions& options)
      : model_(model),
        demos_(demos),
        pipeline_(pipeline),
        world_(world),
        backend_(backend),
        options_(options) {
    for (const auto& name : model_.features) {
      const int i = pipeline_.feature_index(name);
      domains_.push_back(
          i >= 0 ? feature_domain(pipeline_.features[static_cast<std::size_t>(i)], world_)
                 : Range{});
    }
  }

  RehearsalReport run() {
    Replay replay = replay_all();
    if (!report_.supported) return report_;
    const TaskModel before = model_;
    learn_missing_posts(replay);
    adapt_posts(replay);
    end_where_the_robot_ends(replay);
    adapt_pres(replay);
    adapt_goal(replay);
    keep_chains(before);
    return report_;
  }

 private:
  Replay replay_all() {
    Replay out;
    out.per_action.resize(model_.actions.size());
    for (std::size_t d = 0; d < demos_.size(); ++d) {
      const Demonstration& demo = demos_[d];
      if (demo.start.entities.empty()) continue;
      if (!backend_.reset_to(demo.start)) return out;  // report_.supported stays false
      report_.supported = true;
      replay_one(d, out);
    }
    return out;
  }

  void replay_one(std::size_t d, Replay& out) {
    const Demonstration& demo = demos_[d];
    std::vector<std::string> shown;
    for (const auto& s : demo.segments)
      if (model_.action_index(s.action) >= 0 && (shown.empty() || shown.back() != s.action))
        shown.push_back(s.action);
    ExecutionWorld world(pipeline_, world_, model_, backend_);
    std::vector<double> values(world.features.size());
    world.observe(values, true);
    for (const auto& name : intended_sequence(shown)) {
      const int a = model_.action_index(name);
      const int b = world.to_backend[static_cast<std::size_t>(a)];
      const ActionSpec& spec = pipeline_.actions[static_cast<std::size_t>(b)];
      const double limit = spec.timeout.value_or(options_.max_action_s);
      Sample sample;
      sample.demo = d;
      sample.during.push_back(values);
      const double t0 = backend_.time();
      Status status =
          options_.motions && options_.motion_learners
              ? start_action(backend_, b, pipeline_, *options_.motions, *options_.motion_learners)
              : backend_.start(b);
      while (status == Status::Running && backend_.time() - t0 <= limit) {
        backend_.step(world.dt);
        world.observe(values, true);
        sample.during.push_back(values);
        status = backend_.update(b);
      }
      if (status != Status::Success) {
        if (status == Status::Running) backend_.halt(b);
        report_.stopped.push_back(demo.id + ": " + name +
                                  (status == Status::Running ? " ran past " : " failed after ") +
                                  format_double(backend_.time() - t0) + " s");
        return;
      }
      // The tree reads a post-condition until the root has failed for
      // settle_ticks (an object still falling): the value after that.
      for (long t = 0; t < world.settle_ticks(); ++t) {
        backend_.step(world.dt);
        world.observe(values, true);
      }
      sample.end = values;
      out.per_action[static_cast<std::size_t>(a)].push_back(std::move(sample));
    }
    ++report_.rehearsed;
    out.finals.emplace_back(d, values);
  }

  // Widens `c` (of action `a`, side `side`) to hold `v`; `other` (the same
  // action's range on the other side, may be null) gives way.
  void widen(Condition& c, Range* other, double v, const std::string& action,
             const std::string& side, std::size_t demo) {
    if (std::isnan(v) || c.range.contains(v)) return;
    // Beyond what the world makes plausible (a pose 25 m away): no new range.
    if (!domains_[c.feature].contains(v)) return;
    const Range was = c.range;
    const Range next = widened(c.range, v, options_.epsilon, options_.margin, domains_[c.feature]);
    if (other) {
      Range o = *other;
      if (!give_way(o, next, below(o, was))) return;  // it would swallow the other side
      *other = o;
    }
    c.range = next;
    record(action, side, c.feature, was, next, v, demos_[demo].id, "the robot's value");
  }

  void record(const std::string& action, const std::string& side, int feature, const Range& was,
              const Range& now, double v, const std::string& demo, const std::string& why) {
    const std::string& name = model_.features[static_cast<std::size_t>(feature)];
    for (auto& ch : report_.changes)
      if (ch.action == action && ch.side == side && ch.feature == name) {
        ch.after = now;
        ch.value = v;
        if (ch.why.find(why) == std::string::npos) ch.why += "; " + why;
        return;
      }
    report_.changes.push_back(RehearsalChange{action, side, name, was, now, v, demo, why});
  }

  // An action that learned no post-condition cannot be planned as anyone's
  // achiever: the tree skips it (the carry starts with the hand open). A
  // person's change can vanish in the tracking noise where the robot's does
  // not (a hand opened only a little beyond the object closes by less than
  // the fingers' jitter; the robot closes from its open gripper onto the
  // object). Such an action takes the change its primitive makes in every
  // replay: the start values all on one side of the end values (eq. 6's
  // consistent change, on the robot's values), the ends agreeing within a
  // third of the change, the change beyond tau(f) where the pipeline sets
  // one. Two replays at least: one cannot show agreement.
  //
  // An action with post-conditions takes such a change only on a feature of
  // the hand alone (the finger distance: its operands all `hand:`
  // entities), where what the robot does is the robot's own: a person who
  // lets go with the hand barely open shows a release that does not open,
  // the robot's opens its gripper. Without that post-condition the tree
  // halted the release as soon as the object landed, the fingers half open,
  // and the next reach's open-hand condition failed.
  void learn_missing_posts(const Replay& r) {
    for (std::size_t a = 0; a < model_.actions.size(); ++a) {
      ActionModel& act = model_.actions[a];
      const auto& samples = r.per_action[a];
      if (samples.size() < 2) continue;
      const bool any_post = !act.post.empty();
      for (std::size_t f = 0; f < model_.features.size(); ++f) {
        if (any_post && (find_condition(act.post, static_cast<int>(f)) || !of_the_hand(f)))
          continue;
        double slo = INFINITY, shi = -INFINITY, elo = INFINITY, ehi = -INFINITY, change = 0;
        bool measured = true;
        for (const auto& s : samples) {
          const double x = s.during.front()[f], e = s.end[f];
          if (std::isnan(x) || std::isnan(e)) measured = false;
          slo = std::min(slo, x);
          shi = std::max(shi, x);
          elo = std::min(elo, e);
          ehi = std::max(ehi, e);
          change += (e - x) / static_cast<double>(samples.size());
        }
        const int i = pipeline_.feature_index(model_.features[f]);
        const double tau =
            i >= 0 ? pipeline_.features[static_cast<std::size_t>(i)].tau.value_or(0.0) : 0.0;
        const bool apart = elo > shi || ehi < slo;
        if (!measured || !apart || std::abs(change) <= tau || ehi - elo > std::abs(change) / 3)
          continue;
        // Beyond the robot's ends: Alg. 3's margin, or a tenth of the change
        // (an end at 0, an object on its goal, gets a range all the same).
        const double beyond =
            std::max({options_.epsilon * std::max(std::abs(elo), std::abs(ehi)),
                      options_.margin * (ehi - elo), tau, 0.1 * std::abs(change)});
        const Range post{std::max(elo - beyond, domains_[f].lo),
                         std::min(ehi + beyond, domains_[f].hi)};
        if (Condition* pre = find_condition(act.pre, static_cast<int>(f)))
          if (!give_way(pre->range, post, change > 0)) continue;
        act.post.push_back(Condition{static_cast<int>(f), post});
        record(act.name, "post", static_cast<int>(f), Range{NAN, NAN}, post, samples.front().end[f],
               demos_[samples.front().demo].id,
               "learned from the robot's primitive (the demonstrations showed no change)");
      }
      std::sort(act.post.begin(), act.post.end(),
                [](const Condition& x, const Condition& y) { return x.feature < y.feature; });
    }
  }

  // The feature's operands are all the hand's landmarks.
  bool of_the_hand(std::size_t f) const {
    const int i = pipeline_.feature_index(model_.features[f]);
    if (i < 0) return false;
    const auto& spec = pipeline_.features[static_cast<std::size_t>(i)];
    if (spec.operands.empty()) return false;
    for (const int e : spec.operands)
      if (e < 0 || !pipeline_.entities[static_cast<std::size_t>(e)].hand) return false;
    return true;
  }

  void adapt_posts(const Replay& r) {
    for (std::size_t a = 0; a < model_.actions.size(); ++a) {
      ActionModel& act = model_.actions[a];
      for (auto& c : act.post) {
        Condition* pre = find_condition(act.pre, c.feature);
        for (const auto& s : r.per_action[a])
          widen(c, pre ? &pre->range : nullptr, s.end[static_cast<std::size_t>(c.feature)],
                act.name, "post", s.demo);
      }
    }
  }

  // A reactive tree halts an action as soon as its post-condition holds. A
  // person's range can hold along the robot's motion before its primitive
  // is done (the closing fingers pass the person's closed hand before they
  // touch the object: the grasp would be halted holding nothing). The side
  // of such a range that the robot's motion comes from ends just past where
  // the robot's primitive ends, on every feature the action drives to an end
  // of its own: one where its replays end together (within a third of their
  // change). A feature the motion only passes by ends where the replay's
  // start happened to put it (the hand's distance to another block on the
  // way) and is left alone: cut, it held for that start only, and at any
  // other the action's done check never held again. With one replay every
  // feature that changed counts. A cut never passes a replay's end: each
  // replay's end still holds the post-condition.
  void end_where_the_robot_ends(const Replay& r) {
    for (std::size_t a = 0; a < model_.actions.size(); ++a) {
      ActionModel& act = model_.actions[a];
      const auto& samples = r.per_action[a];
      if (act.post.empty() || samples.empty()) continue;
      std::map<int, Range> ends;  // the features it drives -> its replays' ends
      for (const auto& c : act.post) {
        const std::size_t f = static_cast<std::size_t>(c.feature);
        Range e{INFINITY, -INFINITY};
        double change = 0;
        bool measured = true;
        for (const auto& s : samples) {
          const double x = s.during.front()[f], v = s.end[f];
          if (!std::isfinite(x) || !std::isfinite(v)) measured = false;
          e = Range{std::min(e.lo, v), std::max(e.hi, v)};
          change += std::abs(v - x) / static_cast<double>(samples.size());
        }
        if (measured && (samples.size() < 2 || e.width() <= change / 3)) ends[c.feature] = e;
      }
      for (const auto& s : samples) {
        for (int round = 0; round < 8; ++round) {
          std::size_t early = s.during.size();
          for (std::size_t k = 0; k + 1 < s.during.size(); ++k)
            if (holds(act.post, s.during[k].data())) {
              early = k;
              break;
            }
          if (early == s.during.size()) break;
          bool cut = false;
          for (auto& c : act.post) {
            const auto driven = ends.find(c.feature);
            if (driven == ends.end()) continue;
            const std::size_t f = static_cast<std::size_t>(c.feature);
            const double x = s.during[early][f], e = s.end[f];
            if (std::isnan(x) || std::isnan(e) || std::abs(x - e) <= 1e-9 * (1 + std::abs(e)))
              continue;
            // Just past this replay's end, and past every other replay's.
            const double bound = x > e ? std::max(e + 0.1 * (x - e), driven->second.hi)
                                       : std::min(e + 0.1 * (x - e), driven->second.lo);
            const Range was = c.range;
            if (x > e && x > bound && c.range.hi > bound && bound >= c.range.lo) c.range.hi = bound;
            if (x < e && x < bound && c.range.lo < bound && bound <= c.range.hi) c.range.lo = bound;
            if (!(c.range == was)) {
              cut = true;
              record(act.name, "post", c.feature, was, c.range, e, demos_[s.demo].id,
                     "ends where the robot's primitive ends");
            }
          }
          if (!cut) break;
        }
      }
    }
  }

  // While an action runs its guard is checked (guard_range): the robot's
  // values along its own motion must pass it. A value beyond the post range
  // (the far side from the pre range) belongs to the post range. Where the
  // two overlap (the action hardly moves the feature), the far side is the
  // one the post range's middle lies towards (guard_range's), and the post
  // range grows without the pre range giving way: it would have to give up
  // its own start values (a released block falling away from the gripper
  // for a tick or two passed both, and the pre range could not grow over
  // the post range either).
  void adapt_pres(const Replay& r) {
    for (std::size_t a = 0; a < model_.actions.size(); ++a) {
      ActionModel& act = model_.actions[a];
      for (auto& c : act.pre) {
        for (const auto& s : r.per_action[a])
          for (const auto& frame : s.during) {
            const double v = frame[static_cast<std::size_t>(c.feature)];
            if (std::isnan(v) || guard_range(act, c).contains(v)) continue;
            Condition* post = find_condition(act.post, c.feature);
            const bool apart = post && !post->range.overlaps(c.range);
            const bool post_above =
                post && post->range.lo + post->range.hi > c.range.lo + c.range.hi;
            const bool past_post = post && (post_above ? v > post->range.hi : v < post->range.lo);
            if (past_post)
              widen(*post, apart ? &c.range : nullptr, v, act.name, "post", s.demo);
            else
              widen(c, post ? &post->range : nullptr, v, act.name, "pre", s.demo);
          }
      }
    }
  }

  void adapt_goal(const Replay& r) {
    for (auto& g : model_.goal)
      for (const auto& [d, values] : r.finals)
        widen(g, nullptr, values[static_cast<std::size_t>(g.feature)], "", "goal", d);
  }

  // A condition that held an action's old post range (G, another action's
  // pre-condition: the planner's achiever, Alg. 2) holds its new one.
  void keep_chains(const TaskModel& before) {
    for (std::size_t a = 0; a < model_.actions.size(); ++a) {
      for (const auto& c : model_.actions[a].post) {
        const Condition* old = find_condition(before.actions[a].post, c.feature);
        if (!old || old->range == c.range) continue;
        auto widen_to = [&](Condition& x, const Condition* x_before, const std::string& action,
                            const std::string& side) {
          if (!x_before || x.feature != c.feature) return;
          if (!(old->range.lo >= x_before->range.lo && old->range.hi <= x_before->range.hi)) return;
          const Range was = x.range;
          x.range = hull(x.range, c.range);
          if (!(x.range == was))
            record(action, side, x.feature, was, x.range, std::nan(""), demos_.front().id,
                   "holds " + model_.actions[a].name + "'s post");
        };
        for (std::size_t g = 0; g < model_.goal.size(); ++g)
          widen_to(model_.goal[g], find_condition(before.goal, model_.goal[g].feature), "", "goal");
        for (std::size_t b = 0; b < model_.actions.size(); ++b) {
          if (b == a) continue;
          ActionModel& next = model_.actions[b];
          for (auto& p : next.pre) {
            const Condition* p_before = find_condition(before.actions[b].pre, p.feature);
            const Range was = p.range;
            widen_to(p, p_before, next.name, "pre");
            // The pre range grew towards next's own post range: that gives way.
            if (Condition* post = find_condition(next.post, p.feature); post && !(p.range == was))
              give_way(post->range, p.range, below(post->range, was));
          }
        }
      }
    }
  }

  TaskModel& model_;
  const std::vector<Demonstration>& demos_;
  const Pipeline& pipeline_;
  const World* world_;
  Backend& backend_;
  RehearsalOptions options_;
  std::vector<Range> domains_;
  RehearsalReport report_;
};

}  // namespace

RehearsalReport rehearse(TaskModel& model, const std::vector<Demonstration>& demos,
                         const Pipeline& pipeline, const World* world, Backend& backend,
                         const RehearsalOptions& options) {
  return Rehearsal(model, demos, pipeline, world, backend, options).run();
}

}  // namespace ilbert
