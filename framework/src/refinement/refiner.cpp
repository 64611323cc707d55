// The refinement dialogue while the robot runs (paper §3.3, Figure 8B).
#include <spdlog/spdlog.h>

#include <cmath>
#include <set>
#include <sstream>

#include "ilbert/bt_export.hpp"
#include "ilbert/features.hpp"
#include "ilbert/refinement.hpp"
#include "refinement/answer_log.hpp"
#include "refinement/confirmed_motion.hpp"
#include "refinement/tree_queries.hpp"
#include "session/backend_runner.hpp"

namespace ilbert {

namespace {

std::vector<std::string> names_of(const TaskModel& m) {
  std::vector<std::string> n;
  for (const auto& a : m.actions) n.push_back(a.name);
  return n;
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

}  // namespace

struct Refiner::Run {
  Refiner& self;
  const ExecuteOptions& options;
  const Pipeline& pipeline;
  LearnedModel& model;
  PluginPtr<Backend> backend;
  std::unique_ptr<ExecutionWorld> world;
  std::unique_ptr<TreeExecutor> executor;
  std::unique_ptr<BackendRunner> runner;
  RefinementReport report;
  std::vector<double> values;
  long tick = 0;

  Run(Refiner& r, const ExecuteOptions& o)
      : self(r), options(o), pipeline(r.session_.pipeline()), model(r.store_.model()) {
    for (const auto& name : model.model.features) {
      domains.emplace_back();
      for (const auto& f : pipeline.features)
        if (f.name == name) domains.back() = feature_domain(f);
    }
  }

  std::vector<Range> domains;  // feature_domain per model feature: Alg. 3 stays inside

  /// What the user sees: the entities' poses and the facts computed from
  /// them; the backend itself (its primitives' goals) stays out of reach.
  TeacherContext teacher_context() {
    TeacherContext ctx;
    ctx.view.poses = backend->observe(pipeline.entity_names());
    ctx.view.facts = backend->facts();
    ctx.view.time = backend->time();
    std::string seen;
    for (const auto& f : ctx.view.facts) seen += " " + f;
    spdlog::info("the user sees:{}", seen);
    ctx.demos = pipeline.stage("demos") ? &self.session_.demo_source() : nullptr;
    ctx.scratch_dir = self.store_.dir() / "extra_demos";
    return ctx;
  }

  std::vector<std::pair<std::string, std::string>>
      dialogue_so_far;  // of the failure being resolved

  /// Thrown out of a dialogue when the user took back an answer whose change
  /// is already undone: the tick loop ticks the model as it is now.
  struct Restart {};

  refine::AnswerLog answers;  // this run's, for the contradiction check
  long dialogue = 0;          // the current dialogue's number

  void note(RefinementRecord& rec, const std::string& q, const std::string& said) {
    rec.dialogue.emplace_back(q, said);
    dialogue_so_far.emplace_back(q, said);
    spdlog::info("Q: {}  A: {}", q, said);
  }

  std::string info_of(const std::string& action) const {
    const int p = pipeline.action_index(action);
    return p >= 0 ? pipeline.actions[p].info : "";
  }

  /// A late answer: the robot holds still for `seconds` while the world goes
  /// on (the clock counts against max_ticks), then looks again.
  void wait(double seconds) {
    const long n = std::lround(seconds / world->dt);
    for (long i = 0; i < n; ++i) backend->step(world->dt);
    tick += n;
    report.waited_s += seconds;
    world->observe(values, false);
  }

  /// Undoes the change of `revision` in the store and the running tree.
  bool undo(long revision, RefinementRecord& rec) {
    if (revision < 0 || !self.store_.undo(revision)) return false;
    report.records.push_back(self.store_.history().back());
    ++report.undone;
    if (rec.changes.empty() && rec.tree_before_xml.empty()) snapshot = model.model;
    follow.clear();
    rebuild_executor();
    return true;
  }

  /// "My previous answer was wrong": its change is undone, or, given in
  /// this dialogue, the dialogue starts over; either way the tree is ticked
  /// again (Restart).
  void take_back_previous(RefinementRecord& rec) {
    const refine::Said* prev = answers.last();
    if (!prev) return;  // nothing said yet: the question stands
    const long d = prev->dialogue, revision = prev->revision;
    answers.forget(d);
    if (d == dialogue) {
      report.taken_back.insert(report.taken_back.end(), rec.dialogue.begin(), rec.dialogue.end());
      model.model = snapshot;  // nothing of this dialogue is committed
      sync_tree_ranges(model.tree, model.model);
      ++report.undone;
      throw Restart{};
    }
    if (undo(revision, rec)) throw Restart{};
  }

  /// The user contradicts an earlier answer `e` with `s`: ask which stands.
  /// Returns true if the new one does (the earlier one's change is undone).
  bool new_answer_stands(const refine::Said& e, const refine::Said& s, RefinementRecord& rec) {
    Question q;
    q.kind = Question::Kind::Contradiction;
    q.action = s.action;
    q.earlier = e.text;
    q.now = s.text;
    q.text = "Earlier you answered " + e.text + "; now you answer " + s.text +
             ", in a situation I cannot tell apart from that one. Does your new answer stand? "
             "(no: the earlier one stands)";
    q.feature_names = model.model.features;
    q.feature_values = values;
    const Answer a = self.teacher_.ask(q, teacher_context());
    ++report.questions;
    ++report.contradictions;
    note(rec, q.text, a.yes ? "yes" : "no");
    if (!a.yes) return false;
    const long d = e.dialogue, revision = e.revision;
    answers.forget(d);
    undo(revision, rec);
    return true;
  }

  /// One question to the user, with what a person may do instead of
  /// answering: ask what the action does, take back their previous answer,
  /// answer late; an answer contradicting an earlier one is asked about.
  Answer ask(Question q, RefinementRecord& rec) {
    q.feature_names = model.model.features;
    q.feature_values = values;
    for (int round = 0;; ++round) {
      const bool last_round = round >= 4;  // a user who keeps stalling is taken at their word
      Answer a = self.teacher_.ask(q, teacher_context());
      ++report.questions;
      if (a.delay_s > 0) wait(a.delay_s);
      q.feature_values = values;
      if (a.wants_info && !last_round) {
        note(rec, q.text, "(what does " + q.action + " do?)");
        ++report.info_requests;
        q.infos = {info_of(q.action)};
        q.text += " (" + q.action + ": " + q.infos.front() + ")";
        continue;
      }
      if (a.undo_previous && !last_round) {
        note(rec, q.text, "(my previous answer was wrong: undo it)");
        take_back_previous(rec);
        continue;
      }
      const std::string said = q.kind == Question::Kind::ChooseAction
                                   ? (a.action.empty() ? "(none of these)" : a.action)
                               : q.kind == Question::Kind::Demonstrate
                                   ? std::to_string(a.demos.size()) + " demonstrations"
                                   : (a.yes ? "yes" : "no");
      note(rec, q.text, said);
      if (auto s = refine::statement(q, a, said)) {
        s->dialogue = dialogue;
        const refine::Said* e = last_round ? nullptr : answers.contradicted(*s, model.model);
        if (e && !new_answer_stands(*e, *s, rec)) {
          q.withdrawn = said;  // the earlier answer stands: ask again
          continue;
        }
        answers.add(std::move(*s));
      }
      return a;
    }
  }

  RefinementRecord record(const std::string& failure, int action, const std::string& feature) {
    RefinementRecord r;
    r.failure = failure;
    r.action = action >= 0 ? model.model.actions.at(action).name : "";
    r.failed_feature = feature;
    r.feature_names = model.model.features;
    r.feature_values = values;
    r.scenario = options.scenario;
    r.seed = options.seed;
    r.tick = tick;
    return r;
  }

  /// Alg. 3 on the conditions of `set` that `chosen` picks and the current
  /// values violate, each change recorded; returns how many changed.
  template <class Chosen>
  int adapt_where(ConditionSet& set, const std::string& action, const std::string& side,
                  RefinementRecord& rec, Chosen chosen) {
    int changed = 0;
    for (auto& c : set) {
      if (!chosen(c)) continue;
      Range before = c.range;
      if (adapt_range(c.range, values[c.feature], self.options_.epsilon,
                      domains.at(static_cast<std::size_t>(c.feature)))) {
        rec.changes.push_back(
            RangeChange{action, side, model.model.features[c.feature], before, c.range});
        ++changed;
      }
    }
    return changed;
  }

  /// Alg. 3 on every condition of `set` that the current values violate.
  void adapt_set(ConditionSet& set, const std::string& action, const std::string& side,
                 RefinementRecord& rec) {
    adapt_where(set, action, side, rec, [](const Condition&) { return true; });
  }

  /// Alg. 3 on x's post-conditions on the features whose RangeConditions
  /// under `check` (x's post-condition check in the tree) fail now.
  int adapt_failing_check(int x, NodeId check, RefinementRecord& rec) {
    std::set<int> failing;
    refine::failing_features(model.tree, check, values, failing);
    ActionModel& a = model.model.actions[x];
    return adapt_where(a.post, a.name, "post", rec,
                       [&](const Condition& c) { return failing.count(c.feature) > 0; });
  }

  /// The model as it was when the current dialogue began: a record's
  /// changes are the whole difference to it, so replaying the history
  /// reproduces the model exactly.
  TaskModel snapshot;

  static void diff_sets(const ConditionSet& was, const ConditionSet& now, const std::string& action,
                        const std::string& side, const std::vector<std::string>& features,
                        std::vector<RangeChange>& out) {
    for (const auto& c : now) {
      const Condition* old = find_condition(was, c.feature);
      if (old && !(old->range == c.range))
        out.push_back(RangeChange{action, side, features[c.feature], old->range, c.range});
    }
  }

  /// Alg. 3 on the pre-conditions of `action` whose guard fails now: the
  /// guard admits the post range too (guard_range), so a feature still on its
  /// way to the post range is not widened.
  void adapt_pre(int action, RefinementRecord& rec) {
    ActionModel& a = model.model.actions[action];
    adapt_where(a.pre, a.name, "pre", rec,
                [&](const Condition& c) { return !guard_range(a, c).contains(values[c.feature]); });
  }

  /// Re-adapts adjacent actions (Alg. 1 loop), keeps the tree's ranges in
  /// step, records every range that differs from the snapshot and commits.
  void commit(RefinementRecord rec) {
    self.session_.learner().adapt_adjacent(model.model);
    sync_tree_ranges(model.tree, model.model);
    std::vector<RangeChange> changes;
    for (const auto& c : rec.changes)
      if (c.before == c.after) changes.push_back(c);  // a check added to the tree, not a range
    const auto& f = model.model.features;
    for (const auto& was : snapshot.actions)
      if (const ActionModel* now = model.model.find_action(was.name)) {
        diff_sets(was.pre, now->pre, was.name, "pre", f, changes);
        diff_sets(was.post, now->post, was.name, "post", f, changes);
      }
    diff_sets(snapshot.goal, model.model.goal, "", "goal", f, changes);
    // Table 4 counts what the dialogue changed, not what Alg. 1's adjacency
    // step propagated from it; the history keeps both.
    // G is the last action's post-condition (Alg. 1): one change, not two.
    auto mirrors_post = [&](const RangeChange& g) {
      for (const auto& c : rec.changes)
        if (c.side == "post" && c.feature == g.feature) return true;
      return false;
    };
    const bool followed = rec.resolution == "follow_confirmed";
    for (const auto& c : rec.changes)
      if (c.side != "goal" || !mirrors_post(c)) report.table.add(c, followed);
    rec.changes = std::move(changes);
    for (auto& a : rec.added_actions)
      if (const ActionModel* now = model.model.find_action(a.name)) a = *now;
    if (!rec.tree_after_xml.empty())
      rec.tree_after_xml = to_btcpp_xml(model.tree, model.model.features, names_of(model.model));
    self.store_.commit(rec);
    report.records.push_back(self.store_.history().back());
    answers.committed(dialogue, report.records.back().revision);
    rebuild_executor();
  }

  void rebuild_executor() {
    if (executor) executor->halt(*runner);
    executor = std::make_unique<TreeExecutor>(model.tree, world->features.size(),
                                              pipeline.execution.tick_hz);
    runner->remap(backend_indices(model.model, pipeline));
  }

  /// Figure 8B, blue (pre-condition failure, user says no): the tick went
  /// into the branch of an action x because x's post-condition check failed;
  /// that check "sent the tick the wrong way". Adapt it (Alg. 3) and tick
  /// again, until the tick reaches `wanted`. Only checks the tick actually
  /// took are touched: a post-condition elsewhere in the tree that happens to
  /// fail now says nothing about this state. Returns false if it cannot.
  bool backtrack_to(int wanted, RefinementRecord& rec) {
    // First the wanted action's own Fallback: if the part of its
    // post-condition it checks holds, the tick skips the action whatever the
    // others do.
    if (check_more_post(wanted, rec)) sync_tree_ranges(model.tree, model.model);
    for (int round = 0; round < 8; ++round) {
      const auto [x, at] = refine::dry_target(model.tree, values);
      if (x == wanted) return true;
      if (x < 0) return false;
      const auto parents = model.tree.parents();
      NodeId fallback = -1;
      for (NodeId p = parents[at]; p >= 0 && fallback < 0; p = parents[p]) {
        const BtNode& n = model.tree.node(p);
        if ((n.kind == NodeKind::ReactiveFallback || n.kind == NodeKind::Fallback) &&
            !n.children.empty() && subtree_action(model.tree, p) == x)
          fallback = p;
      }
      if (fallback < 0) return false;
      // `wanted` inside x's branch: the tick passed it, its own check holds.
      if (refine::runs_action(model.tree, fallback, wanted)) return false;
      if (adapt_failing_check(x, model.tree.node(fallback).children.front(), rec) == 0)
        return false;
      sync_tree_ranges(model.tree, model.model);
    }
    return refine::dry_target(model.tree, values).first == wanted;
  }

  bool check_more_post(int wanted, RefinementRecord& rec) {
    const auto parents = model.tree.parents();
    for (NodeId id : model.tree.preorder()) {
      const BtNode& n = model.tree.node(id);
      if (n.kind != NodeKind::ReactiveFallback && n.kind != NodeKind::Fallback) continue;
      if (subtree_action(model.tree, id) != wanted || n.children.empty()) continue;
      const NodeId left = n.children.front();
      if (!refine::checks_hold(model.tree, left, values)) continue;
      std::vector<NodeId> added;
      for (const auto& c : model.model.actions[wanted].post)
        if (!c.range.contains(values[c.feature])) {
          added.push_back(model.tree.add_condition(c, model.model.features[c.feature]));
          rec.changes.push_back(RangeChange{model.model.actions[wanted].name, "post",
                                            model.model.features[c.feature], c.range, c.range});
        }
      if (added.empty()) return false;
      if (rec.tree_before_xml.empty())
        rec.tree_before_xml = to_btcpp_xml(model.tree, model.model.features, names_of(model.model));
      NodeId seq = left;
      if (model.tree.node(left).kind != NodeKind::Sequence) {
        seq = model.tree.add_control(NodeKind::Sequence, {left},
                                     model.model.actions[wanted].name + "_done");
        model.tree.node(id).children.front() = seq;
      }
      for (NodeId a : added) model.tree.node(seq).children.push_back(a);
      rec.tree_after_xml = to_btcpp_xml(model.tree, model.model.features, names_of(model.model));
      return true;
    }
    return false;
  }

  /// The action whose post-condition covers the failed feature's current
  /// value, else the one whose pre-condition fails on fewest features.
  int most_helpful(int failed_action, int feature) {
    for (size_t a = 0; a < model.model.actions.size(); ++a)
      if (const Condition* c = find_condition(model.model.actions[a].post, feature))
        if (static_cast<int>(a) != failed_action && !c->range.contains(values[feature]) &&
            holds(model.model.actions[a].pre, values.data()))
          return static_cast<int>(a);
    return failed_action;
  }

  Question choose(const std::string& text, const std::string& suggestion) {
    Question q;
    q.kind = Question::Kind::ChooseAction;
    q.text = text;
    q.suggestion = suggestion;
    for (const auto& a : model.model.actions) {
      q.options.push_back(a.name);
      const int p = pipeline.action_index(a.name);
      q.infos.push_back(p >= 0 ? pipeline.actions[p].info : "");
    }
    return q;
  }

  /// The named action is known but not in the tree (it was shown only in
  /// extra demonstrations the tree was grown from at another condition):
  /// grow the tree at the failed condition from the current state.
  bool grow_here(NodeId failed, RefinementRecord& rec) {
    TaskModel grow_model = model.model;
    ConditionSet now;
    for (int f = 0; f < static_cast<int>(values.size()); ++f)
      now.push_back(Condition{f, Range{values[f], values[f]}});
    grow_model.starts = {now};
    const std::string before =
        to_btcpp_xml(model.tree, model.model.features, names_of(model.model));
    try {
      self.session_.planner().grow(model.tree, failed, grow_model);
    } catch (const TaskError& e) {
      spdlog::warn("cannot grow the tree here: {}", e.what());
      return false;
    }
    sync_tree_ranges(model.tree, model.model);
    rec.tree_before_xml = before;
    rec.tree_after_xml = to_btcpp_xml(model.tree, model.model.features, names_of(model.model));
    rec.resolution = "grow";
    return true;
  }

  /// Green in Figure 8: show the missing actions, learn them, grow the tree
  /// at the failed condition (§3.3.3).
  bool extend(NodeId failed, int failed_action, RefinementRecord& rec) {
    Question q;
    q.kind = Question::Kind::Demonstrate;
    q.action = failed_action >= 0 ? model.model.actions[failed_action].name : "";
    q.failed_feature = model.tree.node(failed).feature;
    q.text =
        "None of the actions I know can get me out of this state. Please demonstrate the missing "
        "actions" +
        (q.action.empty() ? std::string(" up to the end of the task.")
                          : " up to and including " + q.action + ".");
    for (const auto& a : pipeline.actions) q.options.push_back(a.name), q.infos.push_back(a.info);
    Answer ans = ask(q, rec);
    if (ans.demos.empty()) return false;
    TaskModel learned;
    try {
      learned = self.session_.learner().learn(self.session_.prepare_all(ans.demos));
    } catch (const InputError& e) {
      // Demonstrations the learner cannot use (e.g. its checks for a whole
      // task on a part of one): the failure stays unresolved, the run goes on.
      spdlog::warn("cannot learn from the extra demonstrations: {}", e.what());
      note(rec, "(the demonstrations could not be learned from)", e.what());
      return false;
    }
    rec.tree_before_xml = to_btcpp_xml(model.tree, model.model.features, names_of(model.model));
    // New actions join the model; the ones it knows keep their conditions.
    for (auto& a : learned.actions)
      if (!model.model.find_action(a.name)) {
        rec.added_actions.push_back(a);
        model.model.actions.push_back(a);
      }
    if (rec.added_actions.empty()) return false;
    for (auto& s : learned.sequences) {
      rec.added_sequences.push_back(s);
      model.model.sequences.push_back(s);
    }
    for (auto& s : learned.starts) {
      // The learner indexes actions by its own list: re-express nothing, the
      // conditions index features, which both share.
      rec.added_starts.push_back(s);
      model.model.starts.push_back(s);
    }
    // Alg. 1's adjacency step over the new sequences lets the failed
    // condition accept what the last new action leaves behind.
    TaskModel before = model.model;
    self.session_.learner().adapt_adjacent(model.model);
    TaskModel grow_model = model.model;
    grow_model.starts = learned.starts;
    sync_tree_ranges(model.tree, model.model);
    try {
      self.session_.planner().grow(model.tree, failed, grow_model);
    } catch (const TaskError& e) {
      spdlog::warn("cannot grow the tree at {}: {}", q.failed_feature, e.what());
      model.model = before;
      return false;
    }
    sync_tree_ranges(model.tree, model.model);
    rec.resolution = "grow";
    rec.tree_after_xml = to_btcpp_xml(model.tree, model.model.features, names_of(model.model));
    return true;
  }

  refine::ConfirmedMotion follow;  // see its header

  int followed_feature(const TickReport& rep, int was_running,
                       const std::vector<double>& before) const {
    return follow.followed(
        rep, was_running, model.tree, values, before,
        [&](int f) { return refine::moves_with_robot(pipeline, model.model, follow.action(), f); },
        self.options_.epsilon);
  }

  /// Widens the followed guard; false if Alg. 3 changed nothing.
  bool follow_motion(int feature) {
    snapshot = model.model;
    dialogue_so_far.clear();
    ++dialogue;
    ActionModel& a = model.model.actions[follow.action()];
    RefinementRecord rec = record("pre_condition", follow.action(), model.model.features[feature]);
    if (adapt_where(a.pre, a.name, "pre", rec,
                    [&](const Condition& c) { return c.feature == feature; }) == 0)
      return false;
    rec.resolution = "follow_confirmed";
    ++report.followed;
    commit(rec);
    return true;
  }

  /// The root failed with no action running: find out why and fix it.
  /// Returns false if nothing could be changed.
  bool resolve_failure(const TickReport& rep, int last_succeeded) {
    snapshot = model.model;
    dialogue_so_far.clear();
    ++dialogue;
    // Blue: a post-condition not met after its action returned SUCCESS.
    if (last_succeeded >= 0 && !holds(model.model.actions[last_succeeded].post, values.data())) {
      const std::string name = model.model.actions[last_succeeded].name;
      RefinementRecord rec = record("post_condition", last_succeeded, "");
      Question q;
      q.kind = Question::Kind::ActionSucceeded;
      q.action = name;
      q.text = "I finished " + name + ", but the result differs from the demonstrations. Did " +
               name + " succeed?";
      Answer a = ask(q, rec);
      if (a.yes) {
        adapt_set(model.model.actions[last_succeeded].post, name, "post", rec);
        if (model.model.sequences.size() && !model.model.sequences.front().empty() &&
            model.model.sequences.front().back() == name)
          adapt_set(model.model.goal, "", "goal", rec);  // G is the last action's post-condition
        rec.resolution = "adapt_post";
        commit(rec);
        return true;
      }
      rec.resolution = "retry";
      self.store_.commit(rec);
      report.records.push_back(self.store_.history().back());
      answers.committed(dialogue, report.records.back().revision);
      return retry(last_succeeded);
    }
    if (rep.failed_condition < 0) return false;
    const NodeId failed = rep.failed_condition;
    const int feature = model.tree.node(failed).condition.feature;
    const int a = rep.failed_context.role == ConditionRole::Pre ? rep.failed_context.action : -1;
    const std::string fname = model.model.features[feature];
    RefinementRecord rec = record(a >= 0 ? "pre_condition" : "goal_condition", a, fname);
    const std::string aname = a >= 0 ? model.model.actions[a].name : "finish the task";
    Question confirm;
    confirm.kind = Question::Kind::ConfirmNextAction;
    confirm.action = a >= 0 ? aname : "";
    confirm.failed_feature = fname;
    confirm.text = "I am trying to " + aname + " next, but " + fname + " = " +
                   fmt(values[feature]) + " is outside what I saw in the demonstrations. Is " +
                   aname + " the right next step?";
    const bool right = ask(confirm, rec).yes;
    const auto finish = [&] {
      if (!accept_as_goal(rec)) return false;
      rec.failure = "goal_condition";
      rec.action.clear();
      rec.resolution = "adapt_goal";
      commit(rec);
      return true;
    };
    if (right && a < 0) return finish();  // the task is done: the goal check is too narrow
    if (right && a >= 0) {
      // Magenta: the right action, a too narrow pre-condition.
      const int suggestion = most_helpful(a, feature);
      Answer pick = ask(
          choose("Which action should I perform now?", model.model.actions[suggestion].name), rec);
      if (pick.action == kTaskDone) return finish();
      const int b = model.model.action_index(pick.action);
      if (b >= 0) {
        const Condition* was = find_condition(model.model.actions[b].pre, feature);
        const bool up = was && values[feature] > was->range.hi;
        adapt_pre(b, rec);
        rec.resolution = "widen_pre";
        if (!rec.changes.empty()) {
          if (b == a) follow.confirm(a, feature, up);
          commit(rec);
          return true;
        }
      }
    } else {
      Answer pick = ask(choose("Which action should I perform instead?", ""), rec);
      if (pick.action == kTaskDone) return finish();
      const int b = model.model.action_index(pick.action);
      if (b >= 0 && !refine::runs_action(model.tree, model.tree.root, b) &&
          grow_here(failed, rec)) {
        commit(rec);
        return true;
      }
      if (b >= 0) {
        TaskModel saved = model.model;
        if (backtrack_to(b, rec)) {
          // The tick reaches B now; B's own guard may still fail there.
          const bool routed = !rec.changes.empty();
          adapt_pre(b, rec);
          if (!rec.changes.empty()) {
            rec.resolution = routed ? "backtrack_post" : "widen_pre";
            commit(rec);
            return true;
          }
        }
        // The tick cannot be routed there by post-conditions alone: the
        // right action's own pre-condition is too narrow.
        model.model = saved;
        rec.changes.clear();
        adapt_pre(b, rec);
        if (!rec.changes.empty()) {
          rec.resolution = "widen_pre";
          commit(rec);
          return true;
        }
      }
    }
    // Green: no shown action makes progress.
    rec.failure = "unseen_state";
    if (extend(failed, a, rec)) {
      commit(rec);
      return true;
    }
    return false;
  }

  /// "The task is finished": the checks at the top of the tree (the goal G
  /// and the post-conditions of the root's Fallbacks, Alg. 3) accept the
  /// current state, so the next tick ends in SUCCESS.
  bool accept_as_goal(RefinementRecord& rec) {
    adapt_set(model.model.goal, "", "goal", rec);
    const BtNode& root = model.tree.node(model.tree.root);
    for (NodeId child : root.children) {
      const BtNode& n = model.tree.node(child);
      if ((n.kind != NodeKind::ReactiveFallback && n.kind != NodeKind::Fallback) ||
          n.children.empty())
        continue;
      const int x = subtree_action(model.tree, child);
      if (x >= 0) adapt_failing_check(x, n.children.front(), rec);
    }
    return !rec.changes.empty();
  }

  /// "No, it did not succeed": run the action again outside the tree.
  bool retry(int action) {
    Status st = runner->start(action);
    for (int i = 0; i < 20000 && st == Status::Running; ++i) {
      backend->step(world->dt);
      st = runner->update(action);
    }
    return st == Status::Success;
  }
};

Refiner::Refiner(Session& session, ModelStore& store, Teacher& teacher, RefineOptions options)
    : session_(session), store_(store), teacher_(teacher), options_(options) {}

Refiner::~Refiner() = default;

RefinementReport Refiner::execute(const ExecuteOptions& options) {
  Run run(*this, options);
  const Pipeline& p = session_.pipeline();
  run.backend = session_.make_backend(options.scenario);
  run.world = std::make_unique<ExecutionWorld>(p, session_.world(), run.model.model, *run.backend);
  run.runner = std::make_unique<BackendRunner>(*run.backend, run.world->to_backend, run.model.model,
                                               p, run.report.execution);
  run.rebuild_executor();
  run.values.assign(run.world->features.size(), 0.0);
  const long max_ticks = options.max_ticks > 0 ? options.max_ticks : p.execution.max_ticks;
  const long settle = options_.settle_ticks > 0 ? options_.settle_ticks : run.world->settle_ticks();

  long failing = 0;
  int last_succeeded = -1;
  Status status = Status::Running;
  TickReport last;
  int changes = 0;
  int running = -1;                 // the action running after the previous tick
  std::vector<double> before_tick;  // the features at the previous tick
  try {
    run.backend->reset(options.seed);  // a robot that does not answer is a fault from here on
    for (; run.tick < max_ticks; ++run.tick) {
      before_tick = run.values;
      run.world->observe(run.values, true);
      run.world->check_safety();  // before the tree: a guard halts whatever the tree would do
      status = run.executor->tick(run.values.data(), *run.runner);
      last = run.executor->last_tick();
      const int was_running = running;
      running = last.running_action;
      if (options.on_step) options.on_step(*run.backend);
      if (options.on_tick) options.on_tick(last, run.values);
      ++run.report.execution.ticks;
      if (last.succeeded_action >= 0) last_succeeded = last.succeeded_action;
      if (last.running_action >= 0 && last.running_action != last_succeeded) last_succeeded = -1;
      if (status == Status::Success) break;
      if (last.running_action >= 0 && last.running_action != run.follow.action())
        run.follow.clear();
      if (status == Status::Failure) {
        const int f = run.followed_feature(last, was_running, before_tick);
        if (f >= 0 && run.follow_motion(f)) {
          running = was_running;  // the action goes on: tick the widened guard at once
          continue;
        }
      }
      failing = status == Status::Failure ? failing + 1 : 0;
      if (failing >= settle) {
        run.world->observe(run.values, false);
        if (changes >= options_.max_changes) {
          run.report.gave_up = true;
          break;
        }
        const size_t before = run.report.records.size();
        bool fixed = true;
        try {
          fixed = run.resolve_failure(last, last_succeeded);
        } catch (const Run::Restart&) {
          // The user took an answer back: tick the model as it is now. A
          // dialogue started over counts like a change (max_changes).
          if (run.report.records.size() == before) ++changes;
        }
        changes += static_cast<int>(run.report.records.size() - before);
        if (!fixed) {
          run.report.unresolved = run.dialogue_so_far;
          break;
        }
        failing = 0;
        last_succeeded = -1;
        continue;  // the world has not moved: tick the changed tree at once
      }
      run.backend->step(run.world->dt);
    }
    run.executor->halt(*run.runner);
    run.world->finish(run.report.execution, status, run.values);
  } catch (const ExecutionFault& fault) {
    // A fault is no failure of the model: no dialogue, the robot stops.
    stop_on_fault(*run.executor, *run.runner, *run.world, fault, run.values, run.report.execution);
    return std::move(run.report);
  }
  if (status == Status::Failure)
    run.report.execution.failure =
        describe_failure(*run.executor, last, run.values, run.model.model);
  else if (status == Status::Running)
    run.report.execution.failure = "out of ticks (" + std::to_string(max_ticks) + ")";
  else if (!run.report.execution.success)
    run.report.execution.failure = "the tree reached its goal but the success check failed";
  return std::move(run.report);
}

}  // namespace ilbert
