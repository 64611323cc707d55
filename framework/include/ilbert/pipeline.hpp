// A pipeline file: one task, its world, features, actions and stages.
// Format reference: docs/pipeline.md; schema: schemas/pipeline.schema.json.
#pragma once

#include <yaml-cpp/yaml.h>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ilbert/error.hpp"
#include "ilbert/range.hpp"

namespace ilbert {

/// The DSL version this kernel reads (`ilbert: 1`).
inline constexpr int kPipelineVersion = 1;

struct EntitySpec {
  std::string name;   // "trash", "hand.wrist"
  bool hand = false;  // a hand landmark (human during demos, gripper during execution)
  SourceLocation where;
};

/// Role values of one member of a feature family or one binding of a skill,
/// in the roles' declaration order: {{"object", "cube_a"}}.
using RoleBinding = std::vector<std::pair<std::string, std::string>>;

/// The name of a skill's binding: skill(role=value,...), e.g. pick(object=cube_a).
std::string bound_name(const std::string& skill, const RoleBinding& binding);

/// Which consumers a feature is for. Check: only the execution's success check.
enum class FeatureUse { Condition, Classifier, Both, Check };

/// One feature column. Kinds: distance, distance_xy, distance_z (signed
/// z(a) - z(b)), velocity (speed of one entity, m/s), clearance (FCL distance
/// between the two shapes, 0 when touching), contact (1 if clearance <=
/// contact_margin else 0), containment (1 if the first entity's centre lies
/// inside the second's shape, else 0).
struct FeatureSpec {
  std::string name;
  std::string kind;
  std::vector<std::string> of;  // operand entity names
  std::vector<int> operands;    // indices into Pipeline::entities
  FeatureUse use = FeatureUse::Condition;
  std::optional<Range> clamp;     // values clamped into this range
  std::optional<Range> valid;     // omega1(f), omega2(f): outside = outlier (Alg. 1)
  std::optional<double> tau;      // per-feature tau(f) override (metres)
  int smooth = 1;                 // moving average window (frames)
  double contact_margin = 0.005;  // contact kind only
  // What it measures in a person's words (`says:`); empty: the interface
  // makes a phrase from kind and entities.
  std::string says;
  // A member of a family declared with roles: the declared name with its
  // {role} placeholders ("dis_hand_{object}") and this member's values.
  // Empty for a feature declared without roles.
  std::string family;
  RoleBinding binding;
  SourceLocation where;

  bool for_conditions() const { return use == FeatureUse::Condition || use == FeatureUse::Both; }
  bool for_classifier() const { return use == FeatureUse::Classifier || use == FeatureUse::Both; }
};

/// A task action mapped to a backend primitive with its parameters,
/// e.g. move_to_trash: {primitive: move_to, params: {target: trash, offset: [0,0,0.05]}}.
struct ActionSpec {
  std::string name;
  std::string primitive;
  YAML::Node params;  // primitive parameters, validated by the backend
  std::string info;   // one line for teachers ("Move the gripper above the trash")
  std::string label;  // its short name for a person ("Move to the trash"); may be empty
  // One binding of a skill declared with roles (`name` is bound_name(skill,
  // binding)); skill empty for an action declared without roles.
  std::string skill;
  RoleBinding binding;
  /// Seconds (backend time) the action may run; past it the runtime halts it
  /// and stops the run (ExecutionFault, Kind::Timeout). Absent: no limit.
  std::optional<double> timeout;
  /// `motion:` the motion learner (motion_learner.hpp) whose learned motion
  /// this action follows instead of its primitive's own path; "learned" in
  /// the file resolves to stages.motion's plugin, else kDefaultMotionLearner.
  /// Empty: the primitive moves as its params say.
  std::string motion;
  /// The entity the learned motion is relative to: the action's
  /// params.target (a pipeline entity); empty: the hand's position where the
  /// action starts (a release has no target).
  std::string motion_frame;
  SourceLocation where;
  SourceLocation motion_where;  // of `motion:` (or the action)

  /// motions.yaml's key: the skill's name for a skill's bindings (one motion
  /// learned from all of them), else the action's.
  const std::string& motion_key() const { return skill.empty() ? name : skill; }
};

/// The motion learner `motion: learned` means without a stages.motion.
inline constexpr const char* kDefaultMotionLearner = "dmp";

/// stages.<role>: {plugin: NAME, params: {...}}
struct StageSpec {
  std::string role;  // demos, extractor, segmenter, learner, planner, backend, teacher
  std::string plugin;
  YAML::Node params;            // may be Null: the plugin's schema defaults apply
  SourceLocation where;         // of the stage
  SourceLocation params_where;  // of its params (or the stage when absent)
};

/// A named situation for `execute --scenario`: overrides for the backend's
/// params, declared in YAML (never in C++).
struct ScenarioSpec {
  std::string name;
  std::string description;
  YAML::Node backend;  // merged over stages.backend.params
  YAML::Node teacher;  // merged over stages.teacher.params
  SourceLocation where;
};

/// execution.safety: a feature range that must hold on every tick. The
/// runtime checks the guards before ticking the tree and halts the robot
/// when one fails, whatever the tree does (paper §3.2.2: "safety checks ...
/// can be easily integrated"); a missing value fails the guard.
struct SafetyGuard {
  std::string name;
  std::string feature;
  Range range;
  std::string description;
  SourceLocation where;
};

/// How `execute` ticks the tree.
struct ExecutionSpec {
  double tick_hz = 30.0;                      // ticks per simulated second
  int max_ticks = 6000;                       // give up after this many
  ConditionSet success;                       // ground-truth check of task success (feature ranges)
  std::vector<std::string> success_features;  // names, parallel to success
  std::vector<SafetyGuard> safety;            // checked before every tick
  /// Learning replays the demonstrations with the backend's primitives and
  /// widens the conditions to the robot's values (rehearsal.hpp).
  bool rehearse = true;
};

struct Pipeline {
  std::filesystem::path file;  // absolute
  std::filesystem::path dir;   // relative paths resolve against this
  int version = kPipelineVersion;
  std::string task;
  std::string description;
  std::filesystem::path world;  // absolute, may be empty
  std::vector<EntitySpec> entities;
  std::vector<FeatureSpec> features;
  std::vector<ActionSpec> actions;
  std::map<std::string, StageSpec> stages;
  std::vector<ScenarioSpec> scenarios;
  ExecutionSpec execution;
  int demos_per_participant = 3;
  YAML::Node root;  // the parsed document

  int entity_index(const std::string& name) const;
  int feature_index(const std::string& name) const;
  int action_index(const std::string& name) const;
  const StageSpec* stage(const std::string& role) const;
  const ScenarioSpec* scenario(const std::string& name) const;
  /// Entity names, pipeline order (the order of every PoseTrack and PoseFrame).
  std::vector<std::string> entity_names() const;
  /// Names of the condition (resp. classifier) features, pipeline order.
  std::vector<std::string> condition_features() const;
  std::vector<std::string> classifier_features() const;
  std::filesystem::path resolve(const std::string& relative) const;
  /// The hand landmark a learned motion moves (the first `hand:` entity), or
  /// -1; the two finger landmarks whose distance is the aperture (the second
  /// and third), or -1 each.
  int motion_hand() const;
  std::pair<int, int> motion_fingers() const;
};

/// Sets `motion` ("learned" or a motion learner's name) on `action`,
/// resolving "learned" and the frame. Throws InputError at the action if its
/// motion cannot be learned: the pipeline has no hand landmark, or its
/// params.target is not one of the pipeline's entities (the demonstrations
/// must track it).
void set_motion(Pipeline& pipeline, ActionSpec& action, const std::string& motion);
/// `ilbert run --motions learned`: every action whose motion can be learned
/// (set_motion does not throw) follows a learned motion. Returns how many.
int use_learned_motions(Pipeline& pipeline, const std::string& motion = "learned");

/// The stage roles a pipeline may declare, in data-flow order.
const std::vector<std::string>& stage_roles();

/// Parses and checks a pipeline: the schema (schemas/pipeline.schema.json),
/// then the cross references (entities in features, features used, actions'
/// entities in the world, plugins known and of the right kind, their params
/// against their schemas). Throws InputErrors with every problem found.
/// `registry` may be null to skip the plugin checks.
class PluginRegistry;
Pipeline load_pipeline(const std::filesystem::path& file, const PluginRegistry* registry);

/// `base` with `overrides` merged in, recursively for maps (scenarios).
YAML::Node merge_yaml(const YAML::Node& base, const YAML::Node& overrides);

}  // namespace ilbert
