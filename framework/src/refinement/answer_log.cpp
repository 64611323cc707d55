// The user's answers as statements on the next action (answer_log.hpp).
#include "refinement/answer_log.hpp"

#include <algorithm>

namespace ilbert::refine {

std::optional<Said> statement(const Question& q, const Answer& a, const std::string& said) {
  Said s;
  s.values = q.feature_values;
  s.text = "\"" + q.text + "\": " + said;
  switch (q.kind) {
    case Question::Kind::ConfirmNextAction:
      s.action = q.action.empty() ? std::string(kTaskDone) : q.action;
      s.next = a.yes;
      return s;
    case Question::Kind::ChooseAction:
      if (a.action.empty()) return std::nullopt;
      s.action = a.action;
      s.next = true;
      return s;
    case Question::Kind::ActionSucceeded:
      s.action = q.action;
      s.next = !a.yes;
      return s;
    default:
      return std::nullopt;
  }
}

namespace {
bool differs(const Condition& c, const std::vector<double>& a, const std::vector<double>& b) {
  return c.range.contains(a[c.feature]) != c.range.contains(b[c.feature]);
}
}  // namespace

bool equivalent(const TaskModel& model, const std::vector<double>& a,
                const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (const auto& act : model.actions)
    for (const ConditionSet* set : {&act.pre, &act.post})
      for (const auto& c : *set)
        if (differs(c, a, b)) return false;
  for (const auto& c : model.goal)
    if (differs(c, a, b)) return false;
  return true;
}

const Said* AnswerLog::contradicted(const Said& s, const TaskModel& model) const {
  for (auto it = said_.rbegin(); it != said_.rend(); ++it) {
    const Said& e = *it;
    if (e.dialogue == s.dialogue) continue;  // one dialogue's answers build on each other
    const bool clash =
        (e.action == s.action && e.next != s.next) || (e.next && s.next && e.action != s.action);
    if (clash && equivalent(model, e.values, s.values)) return &e;
  }
  return nullptr;
}

void AnswerLog::committed(long dialogue, long revision) {
  for (auto& s : said_)
    if (s.dialogue == dialogue) s.revision = revision;
}

void AnswerLog::forget(long dialogue) {
  std::erase_if(said_, [&](const Said& s) { return s.dialogue == dialogue; });
}

}  // namespace ilbert::refine
