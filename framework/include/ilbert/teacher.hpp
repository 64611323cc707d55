// Teacher plugins answer the refinement dialogue (paper Fig. 8B): a web UI, a
// terminal, or a simulated user.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "ilbert/plugin.hpp"
#include "ilbert/pose_track.hpp"

namespace ilbert {

class DemoSource;

struct Question {
  enum class Kind {
    ConfirmNextAction,  // "I am trying to <action> next. Is that right?"  -> yes
    ChooseAction,       // "Which action should run instead?" (options)    -> action
    ActionSucceeded,    // "Did <action> succeed?"                         -> yes
    Demonstrate,        // "Please show <actions>."                        -> demos
    /// "Earlier you said <earlier>; now you say <now>. Does the new answer
    /// stand?" -> yes: the new one stands, no: the earlier one does.
    Contradiction,
  };
  Kind kind = Kind::ConfirmNextAction;
  std::string text;                  // the sentence a person reads
  std::string action;                // the action the question is about
  std::string suggestion;            // ChooseAction: the most helpful action
  std::vector<std::string> options;  // ChooseAction / Demonstrate: action names
  /// One info line per option; for ConfirmNextAction and ActionSucceeded the
  /// action's own, once the user asked for it (Answer::wants_info).
  std::vector<std::string> infos;
  std::string failed_feature;  // the condition that failed, if any
  std::vector<std::string> feature_names;
  std::vector<double> feature_values;  // the current state
  /// Contradiction: the two answers, as question -> answer sentences.
  std::string earlier, now;
  /// Asked again after the user's own answer to it was withdrawn (the earlier
  /// answer of a Contradiction stood): that answer, so it is not repeated.
  std::string withdrawn;
};

/// A ChooseAction answer that names no action: the task is already finished
/// (the tree's goal check is too narrow for the state the robot reached).
inline constexpr const char* kTaskDone = "done";

struct Answer {
  bool yes = false;
  std::string action;  // ChooseAction: an option, kTaskDone, or empty (none of these)
  std::vector<std::filesystem::path> demos;  // Demonstrate: recordings made
  /// Instead of an answer: "what does this action do?" The engine asks the
  /// same question again with Question::infos filled.
  bool wants_info = false;
  /// Instead of an answer: "my previous answer was wrong" — the engine undoes
  /// the change that answer made (the web UI's Undo button in the dialogue).
  bool undo_previous = false;
  /// How long the user took to answer (seconds). The robot holds still
  /// meanwhile while the world goes on (an object may still fall); the
  /// engine waits that long before it acts on the answer.
  double delay_s = 0.0;
};

/// What a person at the table sees: the poses of the pipeline's entities
/// (objects and hand, the backend's observation) and facts computed from
/// object and hand poses only (Backend::facts: held, open, in, on, near,
/// over, above). Never the robot's internals (its primitives' goals, the
/// tree's state): a teacher cannot reach the backend.
struct PersonView {
  PoseFrame poses;                 // entities in pipeline order
  std::vector<std::string> facts;  // perceptual facts of the true scene
  double time = 0.0;               // seconds since the episode started
};

/// What a teacher may look at and use: the person's view, a demo source to
/// demonstrate with, and where new recordings go.
struct TeacherContext {
  PersonView view;
  DemoSource* demos = nullptr;
  std::filesystem::path scratch_dir;  // where new recordings may go
};

class Teacher : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::Teacher;
  virtual Answer ask(const Question& question, const TeacherContext& context) = 0;
};

}  // namespace ilbert
