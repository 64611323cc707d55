// What the user's answers said about the next action, kept through one
// refined run so that an answer contradicting an earlier one in a situation
// the model cannot tell apart is noticed and asked about (docs/refinement.md,
// "A user who can be wrong"). Kernel-private.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "ilbert/action_model.hpp"
#include "ilbert/teacher.hpp"

namespace ilbert::refine {

/// One answer read as a statement on the next action in a state.
struct Said {
  std::string action;  // an action's name, or kTaskDone
  bool next = false;   // true: it is what runs next here; false: it need not run here
  std::vector<double> values;
  std::string text;    // the question and the answer, as the user saw them
  long dialogue = 0;   // the dialogue (failure) it was given in
  long revision = -1;  // the change that dialogue committed, -1 none (yet)
};

/// The statement an answer makes: Confirm(A) yes/no, Choose B, Succeeded(A)
/// yes (A need not run again) / no (A must run again). None for a
/// demonstration or "none of these".
std::optional<Said> statement(const Question& q, const Answer& a, const std::string& said);

/// Two states are equivalent when every condition of the model (each
/// action's pre- and post-condition, the goal) holds in both or in neither:
/// the model cannot tell them apart, so no tree grown from it can act on
/// two different answers there.
bool equivalent(const TaskModel& model, const std::vector<double>& a, const std::vector<double>& b);

class AnswerLog {
 public:
  /// The earlier statement, from another dialogue, that `s` contradicts in
  /// an equivalent state: the same action run and not run, or two different
  /// actions both next. Null if none.
  const Said* contradicted(const Said& s, const TaskModel& model) const;
  void add(Said s) { said_.push_back(std::move(s)); }
  /// The dialogue `dialogue` committed `revision`.
  void committed(long dialogue, long revision);
  /// Forgets the statements of a dialogue whose change was taken back.
  void forget(long dialogue);
  /// The latest statement, if any.
  const Said* last() const { return said_.empty() ? nullptr : &said_.back(); }

 private:
  std::vector<Said> said_;
};

}  // namespace ilbert::refine
