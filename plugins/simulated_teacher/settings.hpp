// The simulated teacher's params, declared once (ilbert/params.hpp): the
// schema, this struct and the docs table come from settings_params().
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ilbert/params.hpp"

namespace ilbert::simteacher {

struct Settings {
  ParamNode expert;  // rules, checked and read with their lines (rule_check.hpp)
  std::vector<std::vector<std::string>> sequences;
  // A rate is a probability or [lo, hi] (error_model.hpp draws it per participant).
  ParamNode confusion_rate, wrong_success_rate, late_rate, info_rate, notice_rate;
  std::vector<std::vector<std::string>> confusion_pairs;
  std::array<double, 2> late_s{2, 10};
  int demonstrations = 3;
  bool vary_scene = true;
  std::string profile = "careful";
  std::uint64_t seed = 1;
};

inline const Params<Settings>& settings_params() {
  // A probability, or [lo, hi]: each participant (seed) draws theirs uniformly from it.
  static const std::string rate =
      R"json({"oneOf": [{"type": "number", "minimum": 0, "maximum": 1},
      {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": 1}, "minItems": 2, "maxItems": 2}]})json";
  // clang-format off
  static const auto p = Params<Settings>("simulated_teacher params")
      .raw("expert", &Settings::expert, R"json({"type": "array", "items": {"type": "object", "additionalProperties": false, "required": ["next"], "properties": {"next": {"type": "string", "description": "An action name, or 'done'."}, "when": {"type": "array", "items": {"type": "string"}, "default": [], "description": "Facts that must hold."}}}})json", R"json([{"next": "done", "when": []}])json", "The correct next action for the seen state: the first rule whose facts (Backend::facts, computed from poses: held, open, in, on, near, over, above; '!fact' = must not hold) all hold. 'done' = the task is complete.")
      .add("sequences", &Settings::sequences, "Action orders the user knows; a demonstration shows the part from the expert's next action up to the failed one.")
      .raw("confusion_rate", &Settings::confusion_rate, rate, "0", "Probability of answering with the other action of a confusion pair (not once the user read the action's info, nor for a pair whose slip they noticed); a number, or [lo, hi] drawn per participant.")
      .add("confusion_pairs", &Settings::confusion_pairs, "Actions the user may mix up.")
      .raw("wrong_success_rate", &Settings::wrong_success_rate, rate, "0", "Probability of answering 'yes, it succeeded' about an action the user sees must run again; a number, or [lo, hi] drawn per participant.")
      .raw("late_rate", &Settings::late_rate, rate, "0", "Probability that an answer comes late (the robot waits while the world goes on); a number, or [lo, hi] drawn per participant.")
      .add("late_s", &Settings::late_s, "Seconds a late answer takes: [lo, hi], drawn per late answer.").items_min(0)
      .raw("info_rate", &Settings::info_rate, rate, "0", "Probability of asking what the action does before answering a question about it (the answer after reading it is careful); a number, or [lo, hi] drawn per participant.")
      .raw("notice_rate", &Settings::notice_rate, rate, "0", "Probability that the user notices a slip of their previous answer at the next question and undoes it, if its consequence is visible: the step that was right when they slipped (or an earlier one) is still to do; a number, or [lo, hi] drawn per participant.")
      .add("demonstrations", &Settings::demonstrations, "Demonstrations given when asked for the missing actions.").min(1)
      .add("vary_scene", &Settings::vary_scene, "Between extra demonstrations the user sets the scene up anew: the first starts where the robot is stuck, the others keep only the entities named by the facts that called for the shown actions (and the hand if something is held). false: all start where the robot is stuck.")
      .add("profile", &Settings::profile, "Demo-source profile of the user's extra demonstrations.")
      .add("seed", &Settings::seed, "The participant: draws their rates from the ranges, then their slips and the extra demonstrations.").min(0);
  // clang-format on
  return p;
}

}  // namespace ilbert::simteacher
