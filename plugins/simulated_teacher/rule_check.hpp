// What `ilbert validate` checks in simulated_teacher's params beyond their
// schema: every fact of an expert rule is one the tabletop backends report
// (sim_facts.cpp: held:X, open, near/over/above/clear_over/in/on:A:B) about
// entities of the world, `in:` only into a hollow object, and every action
// named (a rule's `next` but `done`, sequences, confusion pairs) is one of the
// pipeline's. Each problem is reported at its own line and column: a rule
// that can never fire (`inside:`, `in:cube:boxx`, a misspelt `done`) would
// otherwise pass silently and the simulated user would answer wrongly.
#pragma once

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "ilbert/pipeline.hpp"
#include "ilbert/plugin.hpp"
#include "ilbert/schema.hpp"
#include "ilbert/world.hpp"

namespace ilbert::simteacher {

class RuleCheck {
 public:
  RuleCheck(const YAML::Node& params, const PluginContext& context) : context_(context) {
    if (context.pipeline && context.pipeline->root && context.pipeline->root.IsMap()) {
      const YAML::Node root = context.pipeline->root;
      const YAML::Node stages = root["stages"];
      const YAML::Node stage = stages && stages.IsMap() ? stages[context.role] : YAML::Node();
      if (stage && stage.IsMap() && stage["params"]) written_.reset(stage["params"]);
      file_ = context.pipeline->file.string();
    }
    entities_.insert("hand");  // the gripper's grasp point in every relation
    if (context.pipeline) {
      for (const auto& e : context.pipeline->entity_names())
        if (e.rfind("hand.", 0) != 0) entities_.insert(e);
      if (!context.pipeline->world.empty()) {
        try {
          const World world = World::load(context.pipeline->world);
          for (const auto& e : world.entities) {
            entities_.insert(e.name);
            if (e.shape && e.shape->hollow) hollow_.insert(e.name);
          }
          with_world_ = true;
        } catch (const InputError&) {
          // The pipeline's own check reports a bad world.
        }
      }
    }
    check(params);
  }

  std::vector<InputError>& errors() { return errors_; }

 private:
  /// Where `value` was written at `path` under the stage's params, or the
  /// params' place if it came from elsewhere (a default, a scenario).
  SourceLocation at(const std::vector<std::string>& path, const std::string& value) const {
    if (!written_) return context_.where;
    YAML::Node n;
    n.reset(written_);  // reset, never `=`: a Node assigns into what it refers to
    for (const auto& key : path) {
      const YAML::Node& view = n;
      if (view.IsSequence()) {
        const size_t i = std::stoul(key);
        if (i >= view.size()) return context_.where;
        n.reset(view[i]);
      } else if (view.IsMap()) {
        const YAML::Node next = view[key];
        if (!next) return context_.where;  // reset() refuses an absent node
        n.reset(next);
      } else {
        return context_.where;
      }
    }
    if (n.IsScalar() && n.Scalar() == value) {
      SourceLocation w = location_of(n, file_);
      if (w.line > 0) return w;
    }
    return context_.where;
  }

  void error(const std::vector<std::string>& path, const std::string& value,
             const std::string& message) {
    errors_.emplace_back(at(path, value), "simulated_teacher: " + message);
  }

  void check_action(const std::vector<std::string>& path, const std::string& name,
                    const std::string& what) {
    if (!context_.pipeline || context_.pipeline->action_index(name) >= 0) return;
    const std::string hint = looks_like_done(name) ? " (did you mean 'done'?)" : "";
    error(path, name, what + " names unknown action '" + name + "'" + hint);
  }

  /// "Done", "dnoe", "don", "done.": one edit or a swap from "done", any case.
  static bool looks_like_done(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const std::string d = "done";
    if (s == d) return true;
    std::string sorted = s, sorted_d = d;
    std::sort(sorted.begin(), sorted.end());
    std::sort(sorted_d.begin(), sorted_d.end());
    if (sorted == sorted_d) return true;
    if (s.size() + 1 < d.size() || s.size() > d.size() + 1) return false;
    size_t i = 0, j = 0, edits = 0;
    while (i < s.size() && j < d.size()) {
      if (s[i] == d[j]) {
        ++i, ++j;
        continue;
      }
      if (++edits > 1) return false;
      if (s.size() > d.size())
        ++i;
      else if (s.size() < d.size())
        ++j;
      else
        ++i, ++j;
    }
    return edits + (s.size() - i) + (d.size() - j) <= 1;
  }

  void check_fact(const std::vector<std::string>& path, const std::string& written) {
    const std::string fact = !written.empty() && written[0] == '!' ? written.substr(1) : written;
    std::vector<std::string> parts;
    size_t from = 0;
    for (;;) {
      const size_t colon = fact.find(':', from);
      parts.push_back(fact.substr(from, colon - from));
      if (colon == std::string::npos) break;
      from = colon + 1;
    }
    static const std::map<std::string, size_t> kArity = {
        {"held", 1},  {"open", 0},       {"near", 2}, {"over", 2},
        {"above", 2}, {"clear_over", 2}, {"in", 2},   {"on", 2}};
    const auto it = kArity.find(parts[0]);
    if (it == kArity.end()) {
      error(path, written,
            "unknown fact '" + parts[0] +
                "' (the facts are held:X, open, near:A:B, over:A:B, above:A:B, clear_over:A:B, "
                "in:A:B, on:A:B)");
      return;
    }
    if (parts.size() - 1 != it->second) {
      error(path, written,
            "'" + written + "': " + parts[0] + " takes " + std::to_string(it->second) +
                (it->second == 1 ? " entity" : " entities") + ", not " +
                std::to_string(parts.size() - 1));
      return;
    }
    for (size_t i = 1; i < parts.size(); ++i) {
      if (entities_.count(parts[i])) continue;
      error(path, written, "'" + written + "': unknown entity '" + parts[i] + "'");
      return;
    }
    if (parts[0] == "in" && with_world_ && !hollow_.count(parts[2]))
      error(path, written,
            "'" + written + "': nothing is ever in " + parts[2] +
                ", which is not hollow (a world shape with hollow: true)");
    if (parts[0] == "held" && parts[1] == "hand")
      error(path, written, "'" + written + "': the hand holds objects, it is not held");
  }

  void check(const YAML::Node& params) {
    const YAML::Node expert = params["expert"];
    for (size_t i = 0; expert && i < expert.size(); ++i) {
      const std::string idx = std::to_string(i);
      const YAML::Node rule = expert[i];
      const std::string next = rule["next"].as<std::string>();
      if (next != "done") check_action({"expert", idx, "next"}, next, "expert rule");
      const YAML::Node when = rule["when"];
      for (size_t j = 0; when && j < when.size(); ++j)
        check_fact({"expert", idx, "when", std::to_string(j)}, when[j].as<std::string>());
    }
    for (const char* key : {"sequences", "confusion_pairs"}) {
      const YAML::Node lists = params[key];
      for (size_t i = 0; lists && i < lists.size(); ++i)
        for (size_t j = 0; j < lists[i].size(); ++j)
          check_action({key, std::to_string(i), std::to_string(j)}, lists[i][j].as<std::string>(),
                       std::string(key) + "[" + std::to_string(i) + "]");
    }
  }

  const PluginContext& context_;
  YAML::Node written_;
  std::string file_;
  std::set<std::string> entities_, hollow_;
  bool with_world_ = false;
  std::vector<InputError> errors_;
};

}  // namespace ilbert::simteacher
