// The refinement dialogue while the robot runs (paper §3.3, Figure 8B): what
// is asked about a failure, and how each answer changes the model.
#include <spdlog/spdlog.h>

#include <set>
#include <sstream>

#include "ilbert/bt_export.hpp"
#include "refinement/run.hpp"
#include "refinement/tree_queries.hpp"

namespace ilbert {

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

}  // namespace

std::string Refiner::Run::exchange_key(const RefinementRecord& rec) const {
  std::string key = rec.failure + "|" + rec.action + "|" + rec.failed_feature;
  for (const auto& qa : dialogue_so_far) key += "|" + qa.second;
  return key;
}

bool Refiner::Run::repeated(const RefinementRecord& rec) const {
  const auto it = repeats.find(exchange_key(rec));
  return it != repeats.end() && it->second >= 2;
}

namespace {

// Every range of the model and the tree's size, exactly.
std::string model_state(const TaskModel& m, const BehaviorTree& tree) {
  std::ostringstream o;
  o.precision(17);
  const auto put = [&](const ConditionSet& set) {
    for (const auto& c : set) o << c.feature << ':' << c.range.lo << ',' << c.range.hi << ';';
    o << '|';
  };
  for (const auto& a : m.actions) {
    o << a.name << '|';
    put(a.pre);
    put(a.post);
  }
  put(m.goal);
  o << tree.size();
  return o.str();
}

}  // namespace

void Refiner::Run::count_exchange(const RefinementRecord& rec) {
  if (rec.changes.empty() && rec.added_actions.empty()) {
    ++repeats[exchange_key(rec)];
    return;
  }
  // A change back to ranges this run had before (made, taken back by an
  // undo, made again) is no way on: the exchange counts as a repeat, so a
  // cycle of answers and undos escalates like one answer repeated.
  if (states_seen.insert(model_state(model.model, model.tree)).second)
    repeats.clear();
  else
    ++repeats[exchange_key(rec)];
}

void Refiner::Run::note(RefinementRecord& rec, const std::string& q, const std::string& said) {
  rec.dialogue.emplace_back(q, said);
  dialogue_so_far.emplace_back(q, said);
  spdlog::info("Q: {}  A: {}", q, said);
}

std::string Refiner::Run::info_of(const std::string& action) const {
  const int p = pipeline.action_index(action);
  return p >= 0 ? pipeline.actions[p].info : "";
}

void Refiner::Run::take_back_previous(RefinementRecord& rec) {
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

bool Refiner::Run::new_answer_stands(const refine::Said& e, const refine::Said& s,
                                     RefinementRecord& rec) {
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

Answer Refiner::Run::ask(Question q, RefinementRecord& rec) {
  if (!decorator_note.empty()) {  // the dialogue's first question says it
    q.text = decorator_note + q.text;
    decorator_note.clear();
  }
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
    const std::string said =
        q.kind == Question::Kind::ChooseAction  ? (a.action.empty() ? "(none of these)" : a.action)
        : q.kind == Question::Kind::Demonstrate ? std::to_string(a.demos.size()) + " demonstrations"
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

bool Refiner::Run::backtrack_to(int wanted, RefinementRecord& rec) {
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
    // The branch in front of the wanted action's in the lowest sequence
    // holding both: while its check fails the tick never gets past it,
    // whatever is widened inside it (a carry whose post-condition fails
    // sends the tick back into the chain before it).
    for (NodeId p = at, q = parents[at]; q >= 0 && fallback < 0; p = q, q = parents[q]) {
      const BtNode& s = model.tree.node(q);
      if ((s.kind != NodeKind::Sequence && s.kind != NodeKind::ReactiveSequence) ||
          !refine::runs_action(model.tree, q, wanted))
        continue;
      const auto& kids = s.children;
      const auto mine = std::find(kids.begin(), kids.end(), p);
      const auto theirs = std::find_if(kids.begin(), kids.end(), [&](NodeId k) {
        return refine::runs_action(model.tree, k, wanted);
      });
      const BtNode& b = model.tree.node(p);
      if (mine < theirs && (b.kind == NodeKind::ReactiveFallback || b.kind == NodeKind::Fallback) &&
          !b.children.empty() && !refine::checks_hold(model.tree, b.children.front(), values) &&
          subtree_action(model.tree, p) >= 0)
        fallback = p;
      break;
    }
    if (fallback >= 0) {
      if (adapt_failing_check(subtree_action(model.tree, fallback),
                              model.tree.node(fallback).children.front(), rec, true) == 0)
        return false;
      sync_tree_ranges(model.tree, model.model);
      continue;
    }
    for (NodeId p = parents[at]; p >= 0 && fallback < 0; p = parents[p]) {
      const BtNode& n = model.tree.node(p);
      if ((n.kind == NodeKind::ReactiveFallback || n.kind == NodeKind::Fallback) &&
          !n.children.empty() && subtree_action(model.tree, p) == x)
        fallback = p;
    }
    if (fallback < 0) return false;
    // `wanted` inside x's branch: the tick passed it, its own check holds.
    if (refine::runs_action(model.tree, fallback, wanted)) return false;
    if (adapt_failing_check(x, model.tree.node(fallback).children.front(), rec, true) == 0)
      return false;
    sync_tree_ranges(model.tree, model.model);
  }
  return refine::dry_target(model.tree, values).first == wanted;
}

bool Refiner::Run::check_more_post(int wanted, RefinementRecord& rec) {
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

int Refiner::Run::most_helpful(int failed_action, int feature) {
  for (size_t a = 0; a < model.model.actions.size(); ++a)
    if (const Condition* c = find_condition(model.model.actions[a].post, feature))
      if (static_cast<int>(a) != failed_action && !c->range.contains(values[feature]) &&
          holds(model.model.actions[a].pre, values.data()))
        return static_cast<int>(a);
  return failed_action;
}

Question Refiner::Run::choose(const std::string& text, const std::string& suggestion) {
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

bool Refiner::Run::grow_here(NodeId failed, RefinementRecord& rec) {
  TaskModel grow_model = model.model;
  ConditionSet now;
  for (int f = 0; f < static_cast<int>(values.size()); ++f)
    now.push_back(Condition{f, Range{values[f], values[f]}});
  grow_model.starts = {now};
  const std::string before = to_btcpp_xml(model.tree, model.model.features, names_of(model.model));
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

bool Refiner::Run::extend(NodeId failed, int failed_action, RefinementRecord& rec) {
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
  std::vector<Demonstration> extra;
  try {
    extra = self.session_.prepare_all(ans.demos);
    learned = self.session_.learner().learn(extra);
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
  update_motions(extra, rec);
  return true;
}

void Refiner::Run::update_motions(const std::vector<Demonstration>& extra, RefinementRecord& rec) {
  if (self.session_.motion_learners().empty()) return;
  self.session_.attach_motions(model);
  for (const auto& [name, learner] : self.session_.motion_learners())
    if (!model.motion_learners.count(name)) model.motion_learners[name] = learner;
  // The extra demonstrations add to the motions of the actions they show;
  // the others stay as they are.
  std::vector<LearnedMotion> next;
  try {
    next = learn_motions(pipeline, extra, model.motion_learners, model.motions);
  } catch (const InputError& e) {
    spdlog::warn("the extra demonstrations change no motion: {}", e.what());
    return;
  }
  for (const auto& m : next) {
    const LearnedMotion* was = nullptr;
    for (const auto& o : model.motions)
      if (o.name == m.name) was = &o;
    if (was && was->segments == m.segments) continue;  // not shown again
    if (was) rec.motions_before.push_back(*was);
    rec.motions_after.push_back(m);
  }
  model.motions = std::move(next);
}

bool Refiner::Run::resolve_failure(const TickReport& rep, int last_succeeded) {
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
    if (!repeated(rec)) return run_again(last_succeeded, rec);
    // Running it again twice changed nothing: what should run instead?
    Answer pick = ask(choose("I ran " + name +
                                 " again twice and the result stays the same. "
                                 "Which action should I perform now?",
                             ""),
                      rec);
    if (pick.action == kTaskDone) return finish_task(rec);
    const int b = model.model.action_index(pick.action);
    if (b >= 0 && b != last_succeeded && !repeated(rec) && send_tick_to(b, rec)) return true;
    stopped = "stopped: running " + name +
              " again changed nothing, and no other action could be reached from here";
    return false;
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
  confirm.text = livelock_note + "I am trying to " + aname + " next, but " + fname + " = " +
                 fmt(values[feature]) + " is outside what I saw in the demonstrations. Is " +
                 aname + " the right next step?";
  const bool right = ask(confirm, rec).yes;
  const auto finish = [&] { return finish_task(rec); };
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
    // The same answer twice already changed nothing: a demonstration instead.
    if (repeated(rec)) {
      rec.failure = "unseen_state";
      if (extend(failed, a, rec)) {
        commit(rec);
        return true;
      }
      stopped = "stopped: the answer '" + pick.action + "' to the same question changed nothing " +
                "twice, and no demonstration could be learned from here";
      return false;
    }
    if (b >= 0 && !refine::runs_action(model.tree, model.tree.root, b) && grow_here(failed, rec)) {
      commit(rec);
      return true;
    }
    if (b >= 0 && send_tick_to(b, rec)) return true;
  }
  // Green: no shown action makes progress.
  rec.failure = "unseen_state";
  if (extend(failed, a, rec)) {
    commit(rec);
    return true;
  }
  return false;
}

bool Refiner::Run::accept_as_goal(RefinementRecord& rec) {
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

bool Refiner::Run::finish_task(RefinementRecord& rec) {
  if (!accept_as_goal(rec)) return false;
  rec.failure = "goal_condition";
  rec.action.clear();
  rec.resolution = "adapt_goal";
  commit(rec);
  return true;
}

bool Refiner::Run::run_again(int action, RefinementRecord& rec) {
  rec.resolution = "retry";
  report.table.add_retry(model.model.actions.at(action).name);
  count_exchange(rec);
  self.store_.commit(rec);
  report.records.push_back(self.store_.history().back());
  answers.committed(dialogue, report.records.back().revision);
  executor->halt(*runner);  // a livelock's dialogue may come while an action runs
  turns.reset();
  return retry(action);
}

bool Refiner::Run::send_tick_to(int b, RefinementRecord& rec) {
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
  model.model = saved;
  rec.changes.clear();
  // The tick skips B because a post-condition check of B holds: by the tree
  // B is done, by the user it is not, as when they answer "no" to "did B
  // succeed?". No range can say so (Alg. 3 only widens): B runs again.
  if (refine::result_holds(model.tree, b, values)) return run_again(b, rec);
  // The tick cannot be routed there by post-conditions alone: the right
  // action's own pre-condition is too narrow.
  adapt_pre(b, rec);
  if (rec.changes.empty()) return false;
  rec.resolution = "widen_pre";
  commit(rec);
  return true;
}

bool Refiner::Run::resolve_livelock(const refine::TakingTurns::Return& back, int returns,
                                    double seconds) {
  snapshot = model.model;
  dialogue_so_far.clear();
  ++dialogue;
  const int a = back.action;
  const std::string aname = model.model.actions[a].name;
  const std::string from = model.model.actions[back.from].name;
  // The check that sent the tick back, and the feature of it that fails now.
  int feature = -1;
  if (back.check >= 0 && model.tree.node(back.check).kind == NodeKind::RangeCondition) {
    const Condition& c = model.tree.node(back.check).condition;
    if (!c.range.contains(values[c.feature])) feature = c.feature;
  }
  const std::string fname = feature >= 0 ? model.model.features[feature] : "";
  RefinementRecord rec = record("livelock", a, fname);
  Question confirm;
  confirm.kind = Question::Kind::ConfirmNextAction;
  confirm.action = aname;
  confirm.failed_feature = fname;
  confirm.text = "I keep going back to " + aname + " while doing " + from + " (" +
                 std::to_string(returns) + " times within " + fmt(seconds) + " s)";
  if (feature >= 0)
    confirm.text += ": " + fname + " = " + fmt(values[feature]) + " is outside what " + aname +
                    " left behind in the demonstrations";
  confirm.text += ". Is " + aname + " the right next step?";
  const bool right = ask(confirm, rec).yes;
  // Blue in Figure 8B: the robot tries an action already executed; the user
  // names the one that should run, and the post-condition check that sent
  // the tick back is adapted so that the tick reaches it.
  const Answer pick = ask(choose(right ? "Which action should I perform now?"
                                       : "Which action should I perform "
                                         "instead?",
                                 right ? aname : from),
                          rec);
  if (pick.action == kTaskDone) return finish_task(rec);
  const int b = model.model.action_index(pick.action);
  // Going back to A is right: no range says otherwise, the run cannot be
  // helped by a change (reported as unresolved).
  if (b < 0 || b == a) return false;
  if (repeated(rec)) {
    stopped = "stopped in a livelock: the answer '" + pick.action +
              "' to the same question changed nothing twice";
    return false;
  }
  return send_tick_to(b, rec);
}

}  // namespace ilbert
