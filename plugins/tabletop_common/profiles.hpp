// Participant profiles of the synthetic demonstrators, after the pilot study
// of the paper (§4.2, Figure 3) and the instructions of the second study
// (§4.3.2: hand wide open unless grasping, start and end at a fixed hand
// position). Every trait is a param; `profiles:` in the plugin params
// defines new ones on top of a built-in base.
#pragma once

#include <yaml-cpp/yaml.h>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "ilbert/error.hpp"
#include "tabletop_common/rng.hpp"

namespace ilbert::tabletop {

/// A humanlike participant's style (motion: humanlike), drawn per participant
/// from the cohort's distributions (humanlike.yaml; docs/simulator.md says
/// what each is and where its default comes from). Rates are per move, per
/// grasp or per demonstration; lengths in metres, times in seconds.
struct HumanStyle {
  bool robot_like = false;            // lift, traverse, lower (§4.2)
  double velocity_skew = 0.9;         // < 1: the speed peaks early
  double curvature = 0.05;            // sideways bulge / path length
  double trajectory_variation = 0.2;  // relative per-demo spread of path and approach
  double lift = 0.08;                 // carried object lifted above the higher end
  double approach_tilt_deg = 20.0;    // hand from above (0) to from the side (90)
  double approach_distance = 0.06;    // pre-grasp via point before the object
  double grasp_height = 0.6;          // pinch height on the object, fraction of its height
  double grasp_variation = 0.1;       // relative per-demo spread of tilt, height, direction
  bool marginal_opening = false;      // opens only marginal_margin beyond the object
  double release_clearance = 0.06;    // object's bottom above the container's top at release
  double release_variation = 0.2;     // relative per-demo spread of that height
  double release_offset = 0.01;       // sd of the release point off the container's centre
  double linger_s = 0.8;              // hand left near the object after the last release
  double pause_rate = 0.1, pause_s = 0.5;
  double hesitation_rate = 0.1;
  double overshoot_rate = 0.1, overshoot = 0.02;
  double regrasp_rate = 0.0;
  double missed_grasp_rate = 0.0;
  bool hand_lost_at_start = false;  // hand untracked at the start of each demo (§4.3.2)
  double hand_lost_s = 2.0;
  double hand_scale = 1.0;  // wrist-to-pinch length / the gripper's wrist offset
};

struct Profile {
  std::string name = "careful";
  // primitive: the robot's primitives performed (primitive_motion.cpp);
  // humanlike: a person's hand (humanlike_motion.cpp, `style`).
  std::string motion = "primitive";
  HumanStyle style;
  // Where the movable, randomised objects are put before each demonstration
  // (within the world's randomize area). stratified: spread over the area's
  // long axis end to end (a participant varying on purpose); random:
  // anywhere; marginal: all demos within a marginal_window (< 10 cm, §4.2).
  std::string placement = "stratified";
  double placement_noise = 0.003;  // sd, metres
  double marginal_window = 0.08;   // metres
  // Hand motion: minimum-jerk, average speed `speed` (m/s), varying by
  // speed_variation (relative sd) per demonstration, never shorter than
  // min_duration seconds.
  double speed = 0.22;
  double speed_variation = 0.1;
  double min_duration = 0.8;
  // straight (min-jerk along the action's path), arc (extra upward bulge of
  // arc_height m), right_angle (one axis at a time, robot-imitating, §4.2).
  std::string trajectory = "straight";
  double arc_height = 0.06;
  double path_deviation = 0.004;  // sd of the sideways mid-path deviation, metres
  double end_precision = 0.0015;  // sd of where a move ends, per axis, metres
  double tremor = 0.0008;         // sd of the hand holding still, metres
  // wide: hand open to open_width (thumb-index, metres) unless grasping
  // (§4.3.2); marginal: open only marginal_margin beyond the object's width.
  std::string grasp_style = "wide";
  double open_width = 0.14;
  double aperture_wobble = 0.0015;  // amplitude of the open hand's slow wobble, metres
  double marginal_margin = 0.02;
  double fingertip_pad = 0.005;  // fingertip landmark beyond the object's surface
  double close_duration = 0.5;   // seconds to close on the object
  double open_duration = 0.5;    // seconds to open when releasing
  double hold_s = 0.6;           // stillness at the end of each action, seconds (slow demos, §4.2)
  // Which of the task's sequences (synthetic_demos `sequences`) a
  // demonstration shows: first | other (the others in turn) | alternate.
  std::string sequence_choice = "first";
  bool start_above_first_target = false;  // hand starts above the first move's goal: it is skipped
  double above_height = 0.03;             // metres above that goal
  bool fixed_start = true;                // start and end at the gripper's home (§4.3.2)
  double start_noise = 0.002;             // sd around home, metres (hand at the gripper, §4.3.2)
  double start_spread = 0.10;             // not fixed: uniform within +-this around home
  double release_height_variation = 0.0;  // uniform +- on the height of a move before a release
  double hand_scale_variation = 0.0;      // relative sd of the wrist offset per participant
  double idle_s = 1.0;                    // still before the first move and after the task, seconds
};

/// The built-in profiles: careful, natural, marginal_placement, robot_like,
/// marginal_grasp, start_above. `pilot` is a mixture: each
/// participant draws traits with the pilot study's frequencies (mix params).
const std::map<std::string, Profile>& builtin_profiles();

/// Frequencies of the `pilot` mixture (§4.2): fraction of participants who
/// moved robot-like (10 of 22), placed marginally (3 of 20 named), opened
/// their hand only marginally, alternated the task's sequences (4 of 20 used
/// the trash task's lid).
struct PilotMix {
  double right_angle = 10.0 / 22.0;
  double marginal_placement = 3.0 / 20.0;
  double marginal_grasp = 9.0 / 20.0;
  double other_sequence = 4.0 / 20.0;
};

/// A profile from YAML traits over `base` (the key `base` is skipped). Throws
/// InputError at the value for an unknown trait, a value not allowed, a
/// negative number or a wrong type.
Profile profile_from_yaml(const YAML::Node& traits, Profile base, const std::string& file);
/// One trait by name (the same checks).
void set_trait(Profile& p, const std::string& key, const YAML::Node& value,
               const std::string& file);

/// One participant of the `pilot` mixture.
Profile draw_pilot_participant(const PilotMix& mix, Rng& rng);

/// Camera-like tracking of one kind of entity (§3.1: MediaPipe hands, ArUco +
/// CMT objects): white jitter, a slowly drifting bias, dropouts in runs,
/// outliers; objects also lose their marker when fast (the tracker holds
/// the last position) and may be misdetected inside a container.
struct CameraTracking {
  double jitter = 0.0, drift = 0.0, drift_time_s = 1.0;
  double dropout_rate = 0.0;
  int dropout_min = 1, dropout_max = 1;
  double outlier_rate = 0.0, outlier_size = 0.0;
  double blur_speed = 0.0, blur_loss = 0.0;  // objects only (0: off)
  double occluded_misdetection = 0.0, misdetection_offset = 0.0;
};

/// One distribution of a cohort file (humanlike.yaml): constant, uniform,
/// normal (clamped), chance or choice. draw() gives a YAML scalar.
struct TraitDistribution {
  std::string trait;
  enum class Kind { Constant, Uniform, Normal, Chance, Choice } kind = Kind::Constant;
  YAML::Node constant;
  double a = 0.0, b = 0.0, lo = -1e300, hi = 1e300;
  std::vector<std::pair<std::string, double>> choices;
  YAML::Node draw(Rng& rng) const;
};

/// The `humanlike` cohort: per-participant trait distributions and the
/// camera-like tracking of their recordings.
struct HumanlikeCohort {
  std::vector<TraitDistribution> participant;  // in file order (the draw order)
  CameraTracking hand, object;
};

/// The built-in cohort (humanlike.yaml, compiled in) with `overrides` (the
/// plugin's `humanlike` param, same keys) merged over it. Throws InputError
/// at the key for an unknown trait, a malformed distribution, a bad value.
HumanlikeCohort load_humanlike_cohort(const YAML::Node& overrides, const SourceLocation& where);

/// One participant of the `humanlike` cohort: careful's traits with every
/// distribution drawn (motion: humanlike).
Profile draw_humanlike_participant(const HumanlikeCohort& cohort, Rng& rng,
                                   const std::string& file);

}  // namespace ilbert::tabletop
