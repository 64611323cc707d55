// Teacher plugins answer the refinement dialogue (paper Fig. 8B): a web UI, a
// terminal, or a simulated user.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "ilbert/plugin.hpp"

namespace ilbert {

class Backend;
class DemoSource;

struct Question {
  enum class Kind {
    ConfirmNextAction,  // "I am trying to <action> next. Is that right?"  -> yes
    ChooseAction,       // "Which action should run instead?" (options)    -> action
    ActionSucceeded,    // "Did <action> succeed?"                         -> yes
    Demonstrate,        // "Please show <actions>."                        -> demos
  };
  Kind kind = Kind::ConfirmNextAction;
  std::string text;                  // the sentence a person reads
  std::string action;                // the action the question is about
  std::string suggestion;            // ChooseAction: the most helpful action
  std::vector<std::string> options;  // ChooseAction / Demonstrate: action names
  std::vector<std::string> infos;    // one info line per option
  std::string failed_feature;        // the condition that failed, if any
  std::vector<std::string> feature_names;
  std::vector<double> feature_values;  // the current state
};

/// A ChooseAction answer that names no action: the task is already finished
/// (the tree's goal check is too narrow for the state the robot reached).
inline constexpr const char* kTaskDone = "done";

struct Answer {
  bool yes = false;
  std::string action;  // ChooseAction: an option, kTaskDone, or empty (none of these)
  std::vector<std::filesystem::path> demos;  // Demonstrate: recordings made
};

/// What a teacher may look at: a simulated teacher reads the backend's ground
/// truth and demonstrates with a demo source.
struct TeacherContext {
  Backend* backend = nullptr;
  DemoSource* demos = nullptr;
  std::filesystem::path scratch_dir;  // where new recordings may go
};

class Teacher : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::Teacher;
  virtual Answer ask(const Question& question, const TeacherContext& context) = 0;
};

}  // namespace ilbert
