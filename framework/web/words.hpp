// The words the pages show a person (docs/web.md, "Words for people"): the
// pipeline's `says:` of a feature and `label:` of an action, or phrases made
// from kind and entities where absent; values in centimetres (distances) or
// cm/s (speeds) with at most three significant digits; the simulator's facts
// and the history's records as sentences. Identifiers and raw ranges stay in
// the JSON beside these words, for the pages' "details".
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ilbert/pipeline.hpp"
#include "ilbert/range.hpp"
#include "ilbert/teacher.hpp"

namespace ilbert::web {

class Words {
 public:
  explicit Words(const Pipeline& pipeline);

  /// "how far the hand is from the trash" (`says:`, or made from kind and entities).
  std::string feature(const std::string& name) const;
  /// "Move to the trash" (`label:`, or made from the name: "Move to trash").
  std::string action(const std::string& name) const;
  /// "the hand", "the trashcan", "the index finger".
  std::string entity(const std::string& name) const;
  /// "94.3 cm", "yes" (containment, contact), "12 cm/s".
  std::string value(const std::string& feature, double v) const;
  /// "94.3 to 95.8 cm".
  std::string range(const std::string& feature, const Range& r) const;
  /// Value and range in the unit shown (for the pages' little picture).
  double scaled(const std::string& feature, double v) const;
  std::string unit(const std::string& feature) const;

  /// The simulator's facts ("on:lid:trashcan") as short sentences, the
  /// strongest relation of each pair only ("the lid is on the trashcan").
  std::vector<std::string> facts(const std::vector<std::string>& facts) const;

  /// {name, says, unit, scale} per feature; {name, label, info} per action.
  nlohmann::json features_json() const;
  nlohmann::json actions_json() const;

  /// A question in words: {text, ask, failing: [{feature, says, value,
  /// range, v, lo, hi, unit}], options: [{name, label, info, learned}]}.
  /// `failing`: the features outside their learned range (name, range);
  /// `previous`: what the person answered just before, in words.
  nlohmann::json question(const Question& q,
                          const std::vector<std::pair<std::string, Range>>& failing,
                          const std::string& previous) const;
  /// What an answer to `q` says, for the next question's context.
  std::string answered(const Question& q, bool yes, const std::string& action) const;

  /// A history.jsonl record as {title, lines}.
  nlohmann::json history(const nlohmann::json& record) const;

 private:
  const Pipeline& p_;
};

/// At most three significant digits, no trailing zeros: 94.3, 0.5, 120.
std::string short_number(double v);

}  // namespace ilbert::web
