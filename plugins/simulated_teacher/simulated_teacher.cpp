// A simulated user for the refinement dialogue (paper Figure 8B). It sees
// what a person at the table sees (TeacherContext::view: poses and facts
// computed from them, never the robot's internals) and answers from an
// ordered list of rules in its params that say which action is right in which
// seen state, so nothing about a task is written in C++. It demonstrates
// missing actions with the pipeline's demo source (the first from the state
// the robot is stuck in, the others from a scene set up anew but for what
// called for them). It can be wrong like the paper's participants (§4.3.3):
// a per-participant error model (error_model.hpp) mixes up two actions, says
// "yes, it succeeded" when it did not, answers late, asks what an action
// does, and may notice a slip of its own at the next question, when the
// scene shows it (no progress since), and undo it.
#include <algorithm>
#include <set>

#include "error_model.hpp"
#include "ilbert/demo_source.hpp"
#include "ilbert/teacher.hpp"
#include "rule_check.hpp"

namespace {

using namespace ilbert;
using simteacher::ErrorModel;

struct Rule {
  std::string next;
  std::vector<std::pair<std::string, bool>> when;  // fact, must hold (false: must not)
};

class SimulatedTeacher : public Teacher {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    simteacher::RuleCheck check(params, context);
    if (!check.errors().empty()) {
      if (check.errors().size() == 1) throw check.errors().front();
      throw InputErrors(std::move(check.errors()));
    }
    const simteacher::Settings s = simteacher::settings_params().read(params, context.where);
    for (const auto& r : *s.expert) {
      Rule rule;
      rule.next = r["next"].as<std::string>();
      for (const auto& f : r["when"]) {
        std::string fact = f.as<std::string>();
        const bool negated = !fact.empty() && fact[0] == '!';
        rule.when.emplace_back(negated ? fact.substr(1) : fact, !negated);
      }
      rules_.push_back(std::move(rule));
    }
    if (rules_.empty())
      throw InputError(context.where, "simulated_teacher: 'expert' needs at least one rule");
    sequences_ = s.sequences;
    demonstrations_ = s.demonstrations;
    profile_ = s.profile;
    vary_scene_ = s.vary_scene;
    seed_ = s.seed;
    errors_ = ErrorModel(s, seed_, context.where);
    if (context.pipeline) {
      entities_ = context.pipeline->entity_names();
      for (const auto& e : context.pipeline->entities)
        if (e.hand) hand_.push_back(e.name);
    }
  }

  Answer ask(const Question& q, const TeacherContext& ctx) override {
    const Rule* rule = expert_rule(ctx.view.facts);
    const std::string truth = rule ? rule->next : "done";
    if (q.kind == Question::Kind::Demonstrate) {
      Answer a;
      a.demos = demonstrate(q, truth, rule, ctx);
      return a;
    }
    if (q.kind == Question::Kind::Contradiction) {
      // Confronted with both answers the user looks again, carefully: the
      // new answer stands unless it was the slip.
      Answer a;
      a.yes = !last_slip_;
      if (last_slip_) errors_.learned(last_slip_action_);  // noticed: no more slips there
      last_slip_ = false;
      return a;
    }
    Answer a;
    // A slip of the previous answer, noticed now: take it back first. A
    // person notices it only by what it did: the scene has not moved on
    // from where they slipped (the step then right is still to do, or an
    // earlier one is). A slip that did no visible harm goes unnoticed. A
    // contradiction (above) puts both answers in front of them instead.
    const bool visible =
        last_slip_ && (truth == last_slip_action_ || before(truth, last_slip_action_));
    if (visible && errors_.draw(errors_.notice_rate)) {
      last_slip_ = false;
      errors_.learned(last_slip_action_);
      a.undo_previous = true;
      return a;
    }
    last_slip_ = false;
    const bool informed = !q.infos.empty() || q.kind == Question::Kind::ChooseAction;
    if (!informed && errors_.draw(errors_.info_rate)) {
      a.wants_info = true;
      return a;
    }
    // Asked again after its answer was withdrawn, or having read what the
    // action does (Question::infos), the user answers with care.
    const bool careful = !q.withdrawn.empty() || errors_.careful_about(q.action) ||
                         (!q.infos.empty() && q.kind != Question::Kind::ChooseAction);
    const std::string believed = careful ? truth : errors_.believed(truth);
    a = answer_for(q, believed);
    if (q.kind == Question::Kind::ActionSucceeded && !a.yes && !careful &&
        errors_.draw(errors_.wrong_success_rate))
      a.yes = true;  // "yes, it succeeded" although it did not
    const Answer right = answer_for(q, truth);
    last_slip_ = a.yes != right.yes || a.action != right.action;
    last_slip_action_ = truth;
    a.delay_s = errors_.delay();
    return a;
  }

 private:
  /// `next` comes before `action` in a sequence the user knows: what
  /// `action` achieved is undone (the trash missed the can).
  bool before(const std::string& next, const std::string& action) const {
    for (const auto& seq : sequences_) {
      const auto n = std::find(seq.begin(), seq.end(), next);
      const auto a = std::find(seq.begin(), seq.end(), action);
      if (n != seq.end() && a != seq.end() && n < a) return true;
    }
    return false;
  }

  /// What the user says if `next` is the action they believe right now.
  Answer answer_for(const Question& q, const std::string& next) const {
    Answer a;
    switch (q.kind) {
      case Question::Kind::ConfirmNextAction:
        a.yes = q.action.empty() ? next == "done" : q.action == next;
        break;
      case Question::Kind::ChooseAction:
        if (next == "done")
          a.action = kTaskDone;
        else if (std::find(q.options.begin(), q.options.end(), next) != q.options.end())
          a.action = next;
        break;
      case Question::Kind::ActionSucceeded:
        // It succeeded if the user would neither do it again now nor go
        // back to an earlier step of the task.
        a.yes = next != q.action && !before(next, q.action);
        break;
      default:
        break;
    }
    return a;
  }

  /// The first rule whose facts hold, or null ("done").
  const Rule* expert_rule(const std::vector<std::string>& facts) const {
    const std::set<std::string> have(facts.begin(), facts.end());
    for (const auto& r : rules_) {
      bool ok = true;
      for (const auto& [fact, must] : r.when) ok = ok && (have.count(fact) > 0) == must;
      if (ok) return &r;
    }
    return nullptr;
  }

  /// The entities a rule's positive facts name ("on:lid:trashcan" -> lid,
  /// trashcan): their situation is why the shown actions are needed.
  std::set<std::string> entities_of(const Rule* rule) const {
    std::set<std::string> out;
    if (!rule) return out;
    for (const auto& [fact, must] : rule->when) {
      if (!must) continue;
      // Something held stays in the hand: the hand stays too.
      if (fact.rfind("held:", 0) == 0) out.insert(hand_.begin(), hand_.end());
      std::size_t from = fact.find(':');
      while (from != std::string::npos) {
        const std::size_t to = fact.find(':', from + 1);
        const std::string part =
            fact.substr(from + 1, to == std::string::npos ? to : to - from - 1);
        if (std::find(entities_.begin(), entities_.end(), part) != entities_.end())
          out.insert(part);
        from = to;
      }
    }
    return out;
  }

  std::vector<std::filesystem::path> demonstrate(const Question& q, const std::string& next,
                                                 const Rule* rule, const TeacherContext& ctx) {
    if (!ctx.demos)
      throw LogicError("simulated_teacher: the pipeline has no demo source to demonstrate with");
    // The missing actions: from the expert's next one up to and including the
    // action whose pre-condition failed, along a sequence the user knows.
    std::vector<std::string> show;
    for (const auto& seq : sequences_) {
      auto from = std::find(seq.begin(), seq.end(), next);
      if (from == seq.end()) continue;
      auto to = q.action.empty() ? seq.end() - 1 : std::find(from, seq.end(), q.action);
      if (to == seq.end()) continue;
      show.assign(from, to + 1);
      break;
    }
    if (show.empty()) return {};
    DemoRequest req;
    // A folder no earlier run of this model wrote (its recordings stay).
    do req.out_dir = ctx.scratch_dir / ("ask_" + std::to_string(++asked_));
    while (std::filesystem::exists(req.out_dir));
    req.demos_per_participant = demonstrations_;
    req.seed = seed_ * 1000 + static_cast<std::uint64_t>(asked_);
    req.profile = profile_;
    req.actions = show;
    PoseFrame now = ctx.view.poses;
    if (now.entities.empty()) now.entities = entities_;
    NoProgress quiet;
    // What called for the shown actions stays; the user resets the rest.
    return demonstrate_from(*ctx.demos, req, now, vary_scene_, entities_of(rule), quiet);
  }

  std::vector<Rule> rules_;
  std::vector<std::vector<std::string>> sequences_;
  ErrorModel errors_;
  int demonstrations_ = 3;
  std::string profile_;
  bool vary_scene_ = true;
  std::uint64_t seed_ = 1;
  int asked_ = 0;
  bool last_slip_ = false;        // the previous answer was not what the user saw
  std::string last_slip_action_;  // the action that answer was about
  std::vector<std::string> entities_;
  std::vector<std::string> hand_;  // the pipeline's hand entities
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(SimulatedTeacher, "simulated_teacher", "1.0.0",
                              simteacher::settings_params())
