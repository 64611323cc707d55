// synthetic_demos: human demonstrations generated in the tabletop world, as
// labelled pose tracks at `fps` with hand landmarks (wrist, thumb, index),
// tracking noise and dropouts (NaN). The task (which actions, which targets)
// is the pipeline's; the hand is a motion model (motion_model.hpp): by
// default the robot's own primitives performed, so humans and robot end where
// the other ends; with `motion: humanlike` a person's hand that goes where a
// person would. Written with Recording::save: learning reads them like any
// recording.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "ilbert/demo_source.hpp"
#include "ilbert/params.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert/recording.hpp"
#include "tabletop_common/motion_model.hpp"
#include "tabletop_common/primitives.hpp"
#include "tabletop_common/profiles.hpp"
#include "tabletop_common/scene.hpp"

namespace ilbert::tabletop {

struct TrackingNoise {
  double hand = 0.002;                // sd of every hand landmark position, metres
  double object = 0.0015;             // sd of every object position, metres
  double dropout_probability = 0.01;  // per entity and frame: a dropout starts
  int dropout_max_frames = 3;         // its length, uniform 1..max frames
};

/// The plugin's params (one declaration: schema, struct, docs table).
struct SyntheticDemosSettings {
  std::string world;  // relative to the pipeline file; empty: the pipeline's
  std::string profile = "careful";
  ParamNode humanlike, profiles, sequences;  // read with their lines below
  // The pilot study's counts, rounded as the paper reports them.
  PilotMix pilot_mix{0.4545, 0.15, 0.45, 0.2};
  double fps = 30.0;
  TrackingNoise tracking;
  std::string wrist = "hand.wrist", thumb = "hand.thumb", index = "hand.index";
  std::string participant_prefix = "p";
  bool label_lead_in = true;
};
const Params<SyntheticDemosSettings>& synthetic_demos_params();

/// A set-up step of a task variant: `entity` put on top of `on` (scene indices).
struct SetupStep {
  int entity = -1;
  int on = -1;
};

/// One of the task's variants (params `sequences`): its set-up and actions.
struct Variant {
  std::string name;
  std::vector<SetupStep> setup;
  std::vector<std::string> actions;
};

/// What one demonstration is: who, which actions, from which start.
struct DemoPlan {
  std::string participant;    // "p01"
  int participant_index = 0;  // 0-based in the cohort
  int demo = 1;               // 1-based within the participant
  int demos_of_participant = 3;
  // Per randomised object (world order): stratified placement's slot of this
  // demo, marginal placement's window centre (0..1 of the area).
  std::vector<int> placement_slots;
  std::vector<double> placement_windows;
  Profile profile;
  double speed_factor = 1.0;  // participant's
  double hand_scale = 1.0;    // participant's
  std::vector<std::string> actions;
  std::vector<SetupStep> setup;             // the variant's set-up steps
  std::vector<std::string> start_entities;  // DemoRequest overrides
  std::vector<Pose> start_poses;
};

class SyntheticDemos : public DemoSource {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override;
  /// configure() with the params read already.
  void configure_settings(const SyntheticDemosSettings& settings, const PluginContext& context);
  /// For tests: an explicit world model and pipeline (kept by pointer).
  void configure_with(const YAML::Node& params, std::shared_ptr<const SceneModel> model,
                      const Pipeline& pipeline, const SourceLocation& where);
  void configure_with(const SyntheticDemosSettings& settings,
                      std::shared_ptr<const SceneModel> model, const Pipeline& pipeline,
                      const SourceLocation& where);

  std::vector<std::filesystem::path> produce(const DemoRequest& request,
                                             Progress& progress) override;

  /// One demonstration in memory (produce = plans + record + save). `seed`
  /// fixes every draw of this demonstration.
  Recording record(const DemoPlan& plan, std::uint64_t seed) const;
  /// The seed produce uses for a plan of a cohort drawn from `cohort_seed`.
  static std::uint64_t demo_seed(std::uint64_t cohort_seed, const DemoPlan& plan);
  /// The plans of a cohort, as produce draws them.
  std::vector<DemoPlan> plan_cohort(const DemoRequest& request) const;

 private:
  Profile profile_named(const std::string& name) const;
  /// The plugin's `tracking` params: Gaussian noise and short dropouts.
  PoseTrack gaussian_track(const std::vector<std::vector<Eigen::Vector3d>>& frames,
                           const RecordedColumns& recorded, Rng& noise) const;

  std::shared_ptr<const SceneModel> model_;
  std::string task_;
  std::vector<std::string> entities_;   // the pipeline's, recorded in this order
  std::vector<PrimitiveSpec> actions_;  // the pipeline's actions, parsed
  std::string default_profile_;
  std::map<std::string, Profile> custom_profiles_;
  PilotMix pilot_mix_;
  HumanlikeCohort humanlike_;
  std::vector<Variant> variants_;
  double fps_ = 30.0;
  TrackingNoise tracking_;
  std::string wrist_name_, thumb_name_, index_name_;
  std::string participant_prefix_ = "p";
  bool label_lead_in_ = true;
  SourceLocation where_;
};

}  // namespace ilbert::tabletop
