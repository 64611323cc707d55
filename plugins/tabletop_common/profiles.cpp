// Built-in participant profiles and their YAML form.
#include "tabletop_common/profiles.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <variant>

#include "ilbert/schema.hpp"

namespace ilbert::tabletop {

const std::map<std::string, Profile>& builtin_profiles() {
  static const std::map<std::string, Profile> profiles = [] {
    std::map<std::string, Profile> m;
    Profile careful;  // the defaults: the second study's instructions (§4.3.2)
    m["careful"] = careful;

    Profile natural = careful;  // the pilot's "as I would usually do it"
    natural.name = "natural";
    natural.placement = "random";
    natural.trajectory = "arc";
    natural.speed = 0.3;
    natural.speed_variation = 0.2;
    natural.path_deviation = 0.015;
    natural.end_precision = 0.01;
    natural.fixed_start = false;
    natural.release_height_variation = 0.03;
    natural.hand_scale_variation = 0.08;
    m["natural"] = natural;

    Profile marginal_placement = careful;  // participants 10, 12, 22 (Figure 3B)
    marginal_placement.name = "marginal_placement";
    marginal_placement.placement = "marginal";
    m["marginal_placement"] = marginal_placement;

    Profile robot_like = careful;  // right-angled moves to help the robot (§4.2)
    robot_like.name = "robot_like";
    robot_like.trajectory = "right_angle";
    m["robot_like"] = robot_like;

    Profile marginal_grasp = careful;  // hand barely wider than the object
    marginal_grasp.name = "marginal_grasp";
    marginal_grasp.grasp_style = "marginal";
    m["marginal_grasp"] = marginal_grasp;

    Profile above = careful;  // hand already above the first target: the first move skipped
    above.name = "start_above";
    above.start_above_first_target = true;
    m["start_above"] = above;
    return m;
  }();
  return profiles;
}

namespace {

// Every YAML-settable trait of a Profile or of its HumanStyle, by name: one
// table that both profile_from_yaml and the cohort loader read.
using Field = std::variant<double Profile::*, std::string Profile::*, bool Profile::*,
                           double HumanStyle::*, bool HumanStyle::*>;
struct Trait {
  const char* key;
  Field field;
  std::vector<std::string> values;  // allowed values of a text trait
};

const std::vector<Trait>& traits() {
  static const std::vector<Trait> t = {
      {"motion", &Profile::motion, {"primitive", "humanlike"}},
      {"placement", &Profile::placement, {"stratified", "random", "marginal"}},
      {"placement_noise", &Profile::placement_noise, {}},
      {"marginal_window", &Profile::marginal_window, {}},
      {"speed", &Profile::speed, {}},
      {"speed_variation", &Profile::speed_variation, {}},
      {"min_duration", &Profile::min_duration, {}},
      {"trajectory", &Profile::trajectory, {"straight", "arc", "right_angle"}},
      {"arc_height", &Profile::arc_height, {}},
      {"path_deviation", &Profile::path_deviation, {}},
      {"end_precision", &Profile::end_precision, {}},
      {"tremor", &Profile::tremor, {}},
      {"grasp_style", &Profile::grasp_style, {"wide", "marginal"}},
      {"open_width", &Profile::open_width, {}},
      {"aperture_wobble", &Profile::aperture_wobble, {}},
      {"marginal_margin", &Profile::marginal_margin, {}},
      {"fingertip_pad", &Profile::fingertip_pad, {}},
      {"close_duration", &Profile::close_duration, {}},
      {"open_duration", &Profile::open_duration, {}},
      {"hold_s", &Profile::hold_s, {}},
      {"sequence_choice", &Profile::sequence_choice, {"first", "other", "alternate"}},
      {"start_above_first_target", &Profile::start_above_first_target, {}},
      {"above_height", &Profile::above_height, {}},
      {"fixed_start", &Profile::fixed_start, {}},
      {"start_noise", &Profile::start_noise, {}},
      {"start_spread", &Profile::start_spread, {}},
      {"release_height_variation", &Profile::release_height_variation, {}},
      {"hand_scale_variation", &Profile::hand_scale_variation, {}},
      {"idle_s", &Profile::idle_s, {}},
      {"robot_like", &HumanStyle::robot_like, {}},
      {"velocity_skew", &HumanStyle::velocity_skew, {}},
      {"curvature", &HumanStyle::curvature, {}},
      {"trajectory_variation", &HumanStyle::trajectory_variation, {}},
      {"lift", &HumanStyle::lift, {}},
      {"approach_tilt_deg", &HumanStyle::approach_tilt_deg, {}},
      {"approach_distance", &HumanStyle::approach_distance, {}},
      {"grasp_height", &HumanStyle::grasp_height, {}},
      {"grasp_variation", &HumanStyle::grasp_variation, {}},
      {"marginal_opening", &HumanStyle::marginal_opening, {}},
      {"release_clearance", &HumanStyle::release_clearance, {}},
      {"release_variation", &HumanStyle::release_variation, {}},
      {"release_offset", &HumanStyle::release_offset, {}},
      {"linger_s", &HumanStyle::linger_s, {}},
      {"pause_rate", &HumanStyle::pause_rate, {}},
      {"pause_s", &HumanStyle::pause_s, {}},
      {"hesitation_rate", &HumanStyle::hesitation_rate, {}},
      {"overshoot_rate", &HumanStyle::overshoot_rate, {}},
      {"overshoot", &HumanStyle::overshoot, {}},
      {"regrasp_rate", &HumanStyle::regrasp_rate, {}},
      {"missed_grasp_rate", &HumanStyle::missed_grasp_rate, {}},
      {"hand_lost_at_start", &HumanStyle::hand_lost_at_start, {}},
      {"hand_lost_s", &HumanStyle::hand_lost_s, {}},
      {"hand_scale", &HumanStyle::hand_scale, {}},
  };
  return t;
}

const Trait* find_trait(const std::string& key) {
  for (const Trait& t : traits())
    if (key == t.key) return &t;
  return nullptr;
}

}  // namespace

void set_trait(Profile& p, const std::string& key, const YAML::Node& value,
               const std::string& file) {
  const Trait* t = find_trait(key);
  if (!t) throw InputError(location_of(value, file), "unknown profile trait '" + key + "'");
  auto fail = [&](const std::string& what) {
    throw InputError(location_of(value, file), "profile trait '" + key + "': " + what);
  };
  if (!value.IsScalar()) fail("expected a scalar");
  try {
    std::visit(
        [&](auto member) {
          using M = decltype(member);
          if constexpr (std::is_same_v<M, std::string Profile::*>) {
            const std::string v = value.as<std::string>();
            if (std::find(t->values.begin(), t->values.end(), v) == t->values.end())
              fail("'" + v + "' is not one of the allowed values");
            p.*member = v;
          } else if constexpr (std::is_same_v<M, double Profile::*>) {
            const double v = value.as<double>();
            if (!std::isfinite(v) || v < 0.0) fail("expected a number >= 0");
            p.*member = v;
          } else if constexpr (std::is_same_v<M, bool Profile::*>) {
            p.*member = value.as<bool>();
          } else if constexpr (std::is_same_v<M, double HumanStyle::*>) {
            const double v = value.as<double>();
            if (!std::isfinite(v) || v < 0.0) fail("expected a number >= 0");
            p.style.*member = v;
          } else {
            p.style.*member = value.as<bool>();
          }
        },
        t->field);
  } catch (const YAML::BadConversion&) {
    fail("'" + value.as<std::string>() + "' has the wrong type");
  }
}

Profile profile_from_yaml(const YAML::Node& traits_node, Profile p, const std::string& file) {
  for (const auto& kv : traits_node) {
    const std::string key = kv.first.as<std::string>();
    if (key == "base") continue;
    set_trait(p, key, kv.second, file);
  }
  return p;
}

Profile draw_pilot_participant(const PilotMix& mix, Rng& rng) {
  Profile p = builtin_profiles().at("natural");
  p.name = "pilot";
  // Draw every trait whatever the others, so one frequency's change does not
  // reshuffle the rest of the cohort.
  const bool right_angle = rng.chance(mix.right_angle);
  const bool marginal_placement = rng.chance(mix.marginal_placement);
  const bool marginal_grasp = rng.chance(mix.marginal_grasp);
  const bool other = rng.chance(mix.other_sequence);
  if (right_angle) p.trajectory = "right_angle";
  if (marginal_placement) p.placement = "marginal";
  if (marginal_grasp) p.grasp_style = "marginal";
  if (other) p.sequence_choice = "alternate";
  return p;
}

}  // namespace ilbert::tabletop
