// The rehearsal: between learning (Alg. 1) and planning (Alg. 2) the robot
// replays every demonstration's actions with its own primitives, from the
// state the person started in, in a backend that can set up a state (a
// simulator, or a real robot's planning copy; Backend::reset_to). Where the
// robot's values leave what the person showed, only the robot's embodiment
// differs: its open gripper is wider than an open hand, its grasp point is
// elsewhere on the object, it releases from another height. Those ranges are
// widened to hold the robot's values, so the tree does not ask the user about
// each of them on every new task; every widening is reported
// (docs/algorithms.md, "The rehearsal").
#pragma once

#include <string>
#include <vector>

#include "ilbert/action_model.hpp"
#include "ilbert/backend.hpp"
#include "ilbert/motions.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert/world.hpp"

namespace ilbert {

/// One range the rehearsal widened.
struct RehearsalChange {
  std::string action;  // empty for the goal
  std::string side;    // "pre", "post" or "goal"
  std::string feature;
  Range before, after;  // before: NaN for a condition the rehearsal learned (none before)
  double value = 0;     // the robot's value that was outside (NaN: a consequence)
  std::string demo;     // the demonstration whose replay showed it
  /// "the robot's value" (widened to it); "ends where the robot's primitive
  /// ends" (the side the robot's motion comes from cut back, so a reactive
  /// tree does not halt the action before its primitive is done); "holds
  /// A's post" (widened with the post-condition of A it held); "learned
  /// from the robot's primitive (...)" (a post-condition of an action that
  /// learned none, `before` NaN).
  std::string why;
};

/// The learned tree ticked without a teacher from the demonstrations'
/// starts (dry_run.hpp).
struct DryRunReport {
  int starts = 0;                     // demonstrations with a start the backend could set up
  int reached = 0;                    // of them, runs whose tree returned SUCCESS
  std::vector<std::string> failures;  // "p01_d2: goal dis_xy_cube_box in [...] failed: ..."
};

struct RehearsalReport {
  bool supported = false;  // the backend could set up the demonstrations' starts
  int rehearsed = 0;       // demonstrations replayed to their end
  /// Demonstrations whose replay stopped: "p01_d2: grasp_cube failed after 3.1 s".
  std::vector<std::string> stopped;
  std::vector<RehearsalChange> changes;
  /// The order of G the kept tree was planned with (dry_run.hpp) and its dry run.
  std::string goal_order = "as learned";
  DryRunReport dry_run;
};

struct RehearsalOptions {
  /// Beyond the robot's value a widened range reaches Alg. 3's margin
  /// epsilon |v| (the robot's next start is another placement, its grasp
  /// sits a few millimetres elsewhere), or `margin` of its new width where
  /// that is more (a value near 0).
  double epsilon = 0.1;
  double margin = 0.1;
  /// An action that runs longer than this (seconds) without a `timeout` of
  /// its own stops the replay.
  double max_action_s = 60;
  /// The learned motions the actions follow (motions.hpp); null: every
  /// action runs its primitive. Both must outlive the rehearsal.
  const std::vector<LearnedMotion>* motions = nullptr;
  const MotionLearners* motion_learners = nullptr;
};

/// The sequence a demonstration intended: an action shown again (a missed
/// grasp shown anew) cuts the sequence back to its first showing.
std::vector<std::string> intended_sequence(const std::vector<std::string>& shown);

/// Replays `demos` (each from its `start`, along model.sequences) on
/// `backend` and widens `model`'s ranges where the robot's values lie
/// outside: an action's pre-condition (its guard, while it runs), its
/// post-condition (after it and the world settled), G (after the last
/// action). Every condition that held a widened post-condition before holds
/// it after (G, the next actions' pre-conditions), so the planner still
/// chains the same achievers; a widening never makes an action's pre- and
/// post-condition overlap (the other range gives way). A post-condition
/// that holds along the robot's motion before its primitive ends is cut back
/// on the side the motion comes from, just past where the primitive ends
/// (the only narrowing). `backend` must have
/// its actions bound. Without start poses or a backend that cannot set up a
/// state, nothing changes (supported = false).
RehearsalReport rehearse(TaskModel& model, const std::vector<Demonstration>& demos,
                         const Pipeline& pipeline, const World* world, Backend& backend,
                         const RehearsalOptions& options = {});

}  // namespace ilbert
