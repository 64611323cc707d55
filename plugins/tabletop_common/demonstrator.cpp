// synthetic_demos: a simulated human performing the pipeline's actions in the
// tabletop world, recorded as a labelled pose track.
#include "tabletop_common/demonstrator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "ilbert/schema.hpp"
#include "tabletop_common/camera_tracking.hpp"

namespace ilbert::tabletop {

const Params<SyntheticDemosSettings>& synthetic_demos_params() {
  using S = SyntheticDemosSettings;
  // clang-format off
  static const auto p = Params<S>("synthetic_demos params", "Synthetic human demonstrators in the tabletop world (docs/simulator.md). A cohort is N participants x demos_per_participant demonstrations, reproducible from its seed.")
      .add("world", &S::world, "World file relative to the pipeline file; empty = the pipeline's world.").format("path")
      .add("profile", &S::profile, "Participant profile when the request names none: careful, natural, marginal_placement, robot_like, marginal_grasp, start_above, pilot (a mixture with the pilot study's frequencies), humanlike (a cohort drawn per participant from `humanlike`), or one of `profiles`.")
      .raw("humanlike", &S::humanlike, R"json({"type": "object"})json", "{}", "Overrides of the built-in humanlike cohort (humanlike.yaml, docs/simulator.md): `participant` (trait -> value or distribution: {uniform: [lo, hi]}, {normal: [mean, sd], range: [lo, hi]}, {chance: p}, {choice: {VALUE: p}}) and `tracking` (hand, object: camera-like noise). Checked when the plugin is configured.")
      .raw("profiles", &S::profiles, R"json({"additionalProperties": {"additionalProperties": false, "properties": {"above_height": {"description": "Height above that goal, metres.", "minimum": 0, "type": "number"}, "aperture_wobble": {"description": "Amplitude of the open hand's wobble, metres.", "minimum": 0, "type": "number"}, "arc_height": {"description": "arc: extra upward bulge, metres.", "minimum": 0, "type": "number"}, "base": {"default": "careful", "description": "Built-in profile these traits modify.", "type": "string"}, "close_duration": {"description": "Seconds to close on an object.", "exclusiveMinimum": 0, "type": "number"}, "end_precision": {"description": "End point sd per axis, metres.", "minimum": 0, "type": "number"}, "fingertip_pad": {"description": "Fingertip landmark beyond the object's surface, metres.", "minimum": 0, "type": "number"}, "fixed_start": {"description": "Start and end at the gripper's home.", "type": "boolean"}, "grasp_style": {"description": "wide | marginal finger opening.", "enum": ["wide", "marginal"], "type": "string"}, "hand_scale_variation": {"description": "Relative sd of the participant's wrist offset.", "minimum": 0, "type": "number"}, "hold_s": {"description": "Stillness at the end of each action, seconds.", "minimum": 0, "type": "number"}, "idle_s": {"description": "Unlabelled stillness before and after the task, seconds.", "minimum": 0, "type": "number"}, "marginal_margin": {"description": "marginal: opening beyond the object's width, metres.", "minimum": 0, "type": "number"}, "marginal_window": {"description": "marginal: width of the window all placements fall in, metres.", "minimum": 0, "type": "number"}, "min_duration": {"description": "Shortest move, seconds.", "exclusiveMinimum": 0, "type": "number"}, "motion": {"description": "primitive (the robot's primitives performed) | humanlike (a person's hand, with the built-in style defaults; the `humanlike` profile draws the style per participant).", "enum": ["primitive", "humanlike"], "type": "string"}, "open_duration": {"description": "Seconds to open on release.", "exclusiveMinimum": 0, "type": "number"}, "open_width": {"description": "wide: thumb-index distance of the open hand, metres.", "exclusiveMinimum": 0, "type": "number"}, "path_deviation": {"description": "Sideways mid-path deviation sd, metres.", "minimum": 0, "type": "number"}, "placement": {"description": "stratified | random | marginal placement of the randomised objects.", "enum": ["stratified", "random", "marginal"], "type": "string"}, "placement_noise": {"description": "Placement sd, metres.", "minimum": 0, "type": "number"}, "release_height_variation": {"description": "Uniform +- height change before a release, metres.", "minimum": 0, "type": "number"}, "sequence_choice": {"description": "Which of `sequences` a demonstration shows: first (always the first), other (the others in turn), alternate (all in turn, starting with the first).", "enum": ["first", "other", "alternate"], "type": "string"}, "speed": {"description": "Average hand speed, m/s.", "exclusiveMinimum": 0, "type": "number"}, "speed_variation": {"description": "Relative sd of the speed per demonstration.", "minimum": 0, "type": "number"}, "start_above_first_target": {"description": "Hand starts above the first move's goal, which is skipped.", "type": "boolean"}, "start_noise": {"description": "fixed_start: sd around home, metres.", "minimum": 0, "type": "number"}, "start_spread": {"description": "not fixed_start: uniform half-width around home, metres.", "minimum": 0, "type": "number"}, "trajectory": {"description": "straight | arc | right_angle.", "enum": ["straight", "arc", "right_angle"], "type": "string"}, "tremor": {"description": "Hand tremor sd while still, metres.", "minimum": 0, "type": "number"}}, "type": "object"}, "type": "object"})json", "{}", "Custom profiles: name -> traits over a built-in base.")
      .group("pilot_mix", "Trait frequencies of the pilot mixture (paper \u00a74.2).")
      .add("pilot_mix.right_angle", &S::pilot_mix, &PilotMix::right_angle, "Fraction moving robot-like (10 of 22).").min(0).max(1)
      .add("pilot_mix.marginal_placement", &S::pilot_mix, &PilotMix::marginal_placement, "Fraction placing the objects within 10 cm (3 of 20).").min(0).max(1)
      .add("pilot_mix.marginal_grasp", &S::pilot_mix, &PilotMix::marginal_grasp, "Fraction opening the hand only marginally (9 of 20 varied their grasp).").min(0).max(1)
      .add("pilot_mix.other_sequence", &S::pilot_mix, &PilotMix::other_sequence, "Fraction alternating between the task's sequences (4 of 20 in the paper's pilot).").min(0).max(1)
      .raw("sequences", &S::sequences, R"json({"items": {"additionalProperties": false, "properties": {"actions": {"description": "The actions of the demonstration, in order.", "items": {"type": "string"}, "minItems": 1, "type": "array"}, "name": {"description": "Shown in logs and errors.", "type": "string"}, "setup": {"description": "Steps that prepare the scene, in order.", "items": {"additionalProperties": false, "properties": {"place_on": {"additionalProperties": false, "description": "`entity` is put on top of `on`.", "properties": {"entity": {"type": "string"}, "on": {"type": "string"}}, "required": ["entity", "on"], "type": "object"}}, "required": ["place_on"], "type": "object"}, "type": "array"}}, "required": ["actions"], "type": "object"}, "type": "array"})json", "[]", "The task's variants, each its set-up steps (done after the objects are placed) and its actions; profiles choose among them (sequence_choice). Empty: one variant showing every action of the pipeline in declaration order.")
      .add("fps", &S::fps, "Frames per second of the recordings (the paper's camera: 30).").above(0)
      .group("tracking", "Simulated tracking imperfections, smoothed later by the features' moving average.")
      .add("tracking.hand_noise", &S::tracking, &TrackingNoise::hand, "sd of each hand landmark position, metres.").min(0)
      .add("tracking.object_noise", &S::tracking, &TrackingNoise::object, "sd of each object position, metres.").min(0)
      .add("tracking.dropout_probability", &S::tracking, &TrackingNoise::dropout_probability, "Chance per entity and frame that a dropout (NaN position) starts.").min(0).max(1)
      .add("tracking.dropout_max_frames", &S::tracking, &TrackingNoise::dropout_max_frames, "Longest dropout, frames (uniform from 1).").min(1)
      .group("hand_landmarks", "Pipeline names of the hand landmarks.")
      .add("hand_landmarks.wrist", &S::wrist, "Wrist landmark name.")
      .add("hand_landmarks.thumb", &S::thumb, "Thumb tip landmark name.")
      .add("hand_landmarks.index", &S::index, "Index fingertip landmark name.")
      .add("participant_prefix", &S::participant_prefix, "Participant ids are this prefix and a 2-digit number; they name the recording folders, so a file name (no '/').").format("file-name")
      .add("label_lead_in", &S::label_lead_in, "Label the still frames before the first movement as the first action (the hand waiting at its start is where that action starts, so the start condition S(d) holds the resting start pose the robot also starts from); false: leave them unlabelled like the way back.");
  // clang-format on
  return p;
}

namespace {

namespace fs = std::filesystem;

void settle(Scene& scene) {
  for (int k = 0; k < 600 && scene.any_falling(); ++k) scene.step(1.0 / 60.0);
}

}  // namespace

void SyntheticDemos::configure(const YAML::Node& params, const PluginContext& context) {
  if (!context.pipeline)
    throw InputError(context.where,
                     "synthetic_demos runs inside a pipeline (it performs its actions)");
  configure_settings(synthetic_demos_params().read(params, context.where), context);
}

void SyntheticDemos::configure_settings(const SyntheticDemosSettings& s,
                                        const PluginContext& context) {
  if (!context.pipeline)
    throw InputError(context.where,
                     "synthetic_demos runs inside a pipeline (it performs its actions)");
  fs::path world_file = context.pipeline->world;
  if (const std::string& w = s.world; !w.empty()) world_file = context.base_dir / w;
  if (world_file.empty())
    throw InputError(context.where,
                     "synthetic_demos needs a world: the pipeline's `world` or param `world`");
  configure_with(s, SceneModel::from_world(World::load(world_file)), *context.pipeline,
                 context.where);
}

void SyntheticDemos::configure_with(const YAML::Node& params,
                                    std::shared_ptr<const SceneModel> model,
                                    const Pipeline& pipeline, const SourceLocation& where) {
  configure_with(synthetic_demos_params().read(params, where), std::move(model), pipeline, where);
}

void SyntheticDemos::configure_with(const SyntheticDemosSettings& s,
                                    std::shared_ptr<const SceneModel> model,
                                    const Pipeline& pipeline, const SourceLocation& where) {
  model_ = std::move(model);
  where_ = where;
  task_ = pipeline.task;
  auto located = [&](const YAML::Node& node) {
    SourceLocation at = location_of(node, where.file);
    return at.line > 0 ? at : where;
  };
  wrist_name_ = s.wrist;
  thumb_name_ = s.thumb;
  index_name_ = s.index;
  entities_.clear();
  for (const auto& e : pipeline.entities) {
    const bool landmark = e.name == wrist_name_ || e.name == thumb_name_ || e.name == index_name_;
    if (!landmark && model_->index(e.name) < 0)
      throw InputError(e.where, "synthetic_demos: entity '" + e.name +
                                    "' is neither in the world " + model_->file() +
                                    " nor a hand landmark");
    entities_.push_back(e.name);
  }
  actions_.clear();
  for (const auto& a : pipeline.actions)
    actions_.push_back(parse_primitive(a, YAML::Node(), *model_));
  variants_.clear();
  for (const auto& v : *s.sequences) {
    Variant variant;
    if (v["name"]) variant.name = v["name"].as<std::string>();
    for (const auto& item : v["actions"]) {
      const std::string name = item.as<std::string>();
      if (pipeline.action_index(name) < 0)
        throw InputError(located(item), "synthetic_demos: sequences names '" + name +
                                            "', not an action of the pipeline");
      variant.actions.push_back(name);
    }
    for (const auto& step : v["setup"]) {
      const YAML::Node on = step["place_on"];
      SetupStep st{model_->index(on["entity"].as<std::string>()),
                   model_->index(on["on"].as<std::string>())};
      for (const char* key : {"entity", "on"})
        if (model_->index(on[key].as<std::string>()) < 0)
          throw InputError(located(on[key]), "synthetic_demos: set-up step names '" +
                                                 on[key].as<std::string>() +
                                                 "', not an entity of the world " + model_->file());
      variant.setup.push_back(st);
    }
    variants_.push_back(std::move(variant));
  }
  if (variants_.empty()) {  // every action, as declared
    Variant all;
    for (const auto& a : pipeline.actions) all.actions.push_back(a.name);
    variants_.push_back(std::move(all));
  }
  fps_ = s.fps;
  tracking_ = s.tracking;
  participant_prefix_ = s.participant_prefix;
  label_lead_in_ = s.label_lead_in;
  pilot_mix_ = s.pilot_mix;
  custom_profiles_.clear();
  for (const auto& kv : *s.profiles) {
    const std::string name = kv.first.as<std::string>();
    const std::string base = kv.second["base"] ? kv.second["base"].as<std::string>() : "careful";
    const auto& builtins = builtin_profiles();
    if (!builtins.count(base))
      throw InputError(located(kv.second["base"]),
                       "synthetic_demos: profile '" + name + "' has unknown base '" + base + "'");
    Profile p = profile_from_yaml(kv.second, builtins.at(base), where.file);
    p.name = name;
    custom_profiles_[name] = p;
  }
  try {
    humanlike_ = load_humanlike_cohort(*s.humanlike, where);
  } catch (const YAML::Exception& e) {  // a key that is no scalar, and the like
    throw InputError(located(*s.humanlike), std::string("synthetic_demos: humanlike: ") + e.what());
  }
  default_profile_ = s.profile;
  profile_named(default_profile_);  // unknown name: an error now, not at produce
}

Profile SyntheticDemos::profile_named(const std::string& name) const {
  if (auto it = custom_profiles_.find(name); it != custom_profiles_.end()) return it->second;
  if (auto it = builtin_profiles().find(name); it != builtin_profiles().end()) return it->second;
  if (name == "pilot") return builtin_profiles().at("natural");      // drawn per participant
  if (name == "humanlike") return builtin_profiles().at("careful");  // drawn per participant
  std::string known = "pilot, humanlike";
  for (const auto& kv : builtin_profiles()) known += ", " + kv.first;
  for (const auto& kv : custom_profiles_) known += ", " + kv.first;
  throw InputError(where_,
                   "synthetic_demos: unknown profile '" + name + "' (known: " + known + ")");
}

std::vector<DemoPlan> SyntheticDemos::plan_cohort(const DemoRequest& request) const {
  const std::string name = request.profile.empty() ? default_profile_ : request.profile;
  const Profile named = profile_named(name);
  if (request.participants < 1 || request.demos_per_participant < 1)
    throw InputError(where_,
                     "synthetic_demos: participants and demos per participant must be >= 1");
  std::vector<DemoPlan> plans;
  for (int p = 0; p < request.participants; ++p) {
    Rng rng(mix_seed(request.seed, static_cast<std::uint64_t>(p) + 1));
    const Profile profile = name == "pilot" ? draw_pilot_participant(pilot_mix_, rng)
                            : name == "humanlike"
                                ? draw_humanlike_participant(humanlike_, rng, where_.file)
                                : named;
    const double speed_factor = std::max(0.5, 1.0 + rng.normal(0.0, profile.speed_variation));
    const double hand_scale = std::max(0.5, 1.0 + rng.normal(0.0, profile.hand_scale_variation));
    const int n = request.demos_per_participant;
    std::vector<int> slots(n);
    for (int d = 0; d < n; ++d) slots[d] = d;
    for (int d = n - 1; d > 0; --d) std::swap(slots[d], slots[rng.integer(0, d)]);  // Fisher-Yates
    const double window = rng.uniform();
    // Every further randomised object is placed independently of the
    // first: its own window (marginal) and stratified slots shifted by its
    // rank, so no two objects share a slot in one demonstration and their
    // relative placement varies too (a Latin square; beyond n objects, its
    // own permutation). In lockstep a relative feature would read the same in
    // every demonstration and become a pre-condition.
    int randomized = 0;
    for (const SceneObject& o : model_->objects())
      randomized += !o.fixture && (o.randomize_hi - o.randomize_lo).norm() > 0.0 ? 1 : 0;
    std::vector<std::vector<int>> object_slots{slots};
    std::vector<double> windows{window};
    for (int k = 1; k < randomized; ++k) {
      Rng own(mix_seed(mix_seed(request.seed, static_cast<std::uint64_t>(p) + 1),
                       7000 + static_cast<std::uint64_t>(k)));
      std::vector<int> s(n);
      for (int d = 0; d < n; ++d) s[d] = k < n ? (slots[d] + k) % n : d;
      if (k >= n)
        for (int d = n - 1; d > 0; --d) std::swap(s[d], s[own.integer(0, d)]);
      object_slots.push_back(std::move(s));
      windows.push_back(own.uniform());
    }
    char id[32];
    std::snprintf(id, sizeof id, "%s%02d", participant_prefix_.c_str(), p + 1);
    for (int d = 0; d < n; ++d) {
      DemoPlan plan;
      plan.participant = id;
      plan.participant_index = p;
      plan.demo = d + 1;
      plan.demos_of_participant = n;
      for (const auto& s : object_slots) plan.placement_slots.push_back(s[d]);
      plan.placement_windows = windows;
      plan.profile = profile;
      plan.speed_factor = speed_factor;
      plan.hand_scale = hand_scale;
      if (!request.actions.empty()) {
        plan.actions = request.actions;
      } else {
        // The profile's choice among the task's variants; with one variant
        // every choice shows it.
        const int n_var = static_cast<int>(variants_.size());
        int v = 0;
        if (profile.sequence_choice == "alternate") v = d % n_var;
        if (profile.sequence_choice == "other" && n_var > 1) v = 1 + d % (n_var - 1);
        plan.actions = variants_[static_cast<std::size_t>(v)].actions;
        plan.setup = variants_[static_cast<std::size_t>(v)].setup;
      }
      plan.start_entities = request.start_entities;
      plan.start_poses = request.start_poses;
      plans.push_back(std::move(plan));
    }
  }
  return plans;
}

std::uint64_t SyntheticDemos::demo_seed(std::uint64_t cohort_seed, const DemoPlan& plan) {
  return mix_seed(mix_seed(cohort_seed, static_cast<std::uint64_t>(plan.participant_index) + 1),
                  1000 + static_cast<std::uint64_t>(plan.demo));
}

Recording SyntheticDemos::record(const DemoPlan& plan, std::uint64_t seed) const {
  if (!model_) throw LogicError("synthetic_demos: record before configure");
  const Profile& profile = plan.profile;
  const GripperConfig& gripper = model_->gripper();
  Rng rng(seed);
  Rng noise(mix_seed(seed, 0x6e6f697365));  // tracking noise: its own stream
  Scene scene(model_);
  scene.reset(rng, false);

  // Before the demonstration the participant places the randomised objects
  // in their area (§4.2), as the profile does it.
  const auto& objects = model_->objects();
  std::size_t k = 0;  // the how-many-th randomised object
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const SceneObject& o = objects[i];
    const Eigen::Vector3d range = o.randomize_hi - o.randomize_lo;
    if (o.fixture || range.norm() <= 0.0) continue;
    const int slot = k < plan.placement_slots.size() ? plan.placement_slots[k] : 0;
    const double placement_window =
        k < plan.placement_windows.size() ? plan.placement_windows[k] : 0.5;
    ++k;
    int long_axis = 0;
    range.maxCoeff(&long_axis);
    Eigen::Vector3d offset = rng.uniform3(o.randomize_lo, o.randomize_hi);
    const double lo = o.randomize_lo[long_axis], hi = o.randomize_hi[long_axis];
    if (profile.placement == "stratified") {
      const int n = plan.demos_of_participant;
      const double fraction = n > 1 ? static_cast<double>(slot) / (n - 1) : 0.5;
      offset[long_axis] = lo + fraction * (hi - lo);
    } else if (profile.placement == "marginal") {
      const double window = std::min(profile.marginal_window, hi - lo);
      const double centre = lo + window / 2 + placement_window * (hi - lo - window);
      offset[long_axis] = rng.uniform(centre - window / 2, centre + window / 2);
    }
    offset.x() += rng.normal(0.0, profile.placement_noise);
    offset.y() += rng.normal(0.0, profile.placement_noise);
    scene.place(static_cast<int>(i), o.initial.position + offset);
  }
  settle(scene);
  for (const SetupStep& step : plan.setup) {  // the variant's set-up, declared in YAML
    scene.place_on(step.entity, step.on, 0.02);
    settle(scene);
  }

  const Eigen::Vector3d wrist_offset = gripper.wrist_offset * plan.hand_scale;
  auto hand_position = [&]() -> Eigen::Vector3d {
    if (profile.fixed_start) return gripper.home + rng.normal3(profile.start_noise);
    return gripper.home + rng.uniform3(Eigen::Vector3d::Constant(-profile.start_spread),
                                       Eigen::Vector3d::Constant(profile.start_spread));
  };
  Eigen::Vector3d start = hand_position();
  // An extra demonstration starts where the robot got stuck (§3.3.3).
  for (std::size_t k = 0; k < plan.start_entities.size() && k < plan.start_poses.size(); ++k) {
    const std::string& name = plan.start_entities[k];
    const Pose& pose = plan.start_poses[k];
    if (!pose.valid()) continue;
    if (name == wrist_name_) {
      start = pose.position - wrist_offset;
    } else if (const int o = model_->index(name); o >= 0 && !objects[o].fixture) {
      scene.place(o, pose.position);
    }
  }
  settle(scene);

  auto spec_of = [&](const std::string& name) -> const PrimitiveSpec& {
    for (const auto& s : actions_)
      if (s.action == name) return s;
    throw InputError(where_, "synthetic_demos: '" + name + "' is not an action of the pipeline");
  };
  std::vector<const PrimitiveSpec*> steps;
  for (const auto& name : plan.actions) steps.push_back(&spec_of(name));
  if (profile.start_above_first_target && !steps.empty() &&
      steps.front()->kind == PrimitiveKind::MoveTo) {
    start = steps.front()->goal(scene) + Eigen::Vector3d(0, 0, profile.above_height) +
            rng.normal3(profile.start_noise);
    steps.erase(steps.begin());
  }
  auto next_grasp = [&](std::size_t from) {
    for (std::size_t k = from; k < steps.size(); ++k)
      if (steps[k]->kind == PrimitiveKind::Grasp) return steps[k]->target;
    return -1;
  };

  std::vector<std::pair<Landmark, int>> recorded;
  for (const auto& name : entities_) {
    if (name == wrist_name_)
      recorded.emplace_back(Landmark::Wrist, -1);
    else if (name == thumb_name_)
      recorded.emplace_back(Landmark::Thumb, -1);
    else if (name == index_name_)
      recorded.emplace_back(Landmark::Index, -1);
    else
      recorded.emplace_back(Landmark::Object, model_->index(name));
  }

  const std::unique_ptr<HandMotion> motion =
      make_motion(scene, profile, rng, fps_, wrist_offset, plan.speed_factor, recorded);
  HandMotion& human = *motion;
  human.begin(start, next_grasp(0));
  human.still(profile.idle_s, next_grasp(0));
  Segmentation labels;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const PrimitiveSpec& spec = *steps[k];
    int first = k == 0 && label_lead_in_ ? 0 : human.frames();
    const PrimitiveSpec* next = k + 1 < steps.size() ? steps[k + 1] : nullptr;
    switch (spec.kind) {
      case PrimitiveKind::MoveTo: {
        Reach reach;
        reach.goal = spec.goal(scene) + rng.normal3(profile.end_precision);
        if (next && next->kind == PrimitiveKind::Release)
          reach.goal.z() +=
              rng.uniform(-profile.release_height_variation, profile.release_height_variation);
        reach.arc = spec.arc;
        reach.target = spec.target;
        reach.grasp = next && next->kind == PrimitiveKind::Grasp ? next->target : -1;
        reach.release = next && next->kind == PrimitiveKind::Release;
        reach.next_grasp = next_grasp(k + 1);
        human.move(reach);
        break;
      }
      case PrimitiveKind::Grasp: {
        auto grasp = [&] {
          // A hand already where it can close just closes.
          if (spec.approach && !human.ready_to_grasp(spec.target, spec.goal(scene))) {
            Reach approach;
            approach.goal = spec.goal(scene);
            approach.target = approach.grasp = approach.next_grasp = spec.target;
            human.move(approach);
          }
          return human.close_on(spec.target);
        };
        // A grasp that closed on nothing is shown again, labelled as what it
        // is: the failed grasp, the reach again (if the task has one before
        // it), the grasp again. At most twice.
        bool held = grasp();
        for (int again = 0; !held && again < 2; ++again) {
          human.still(profile.hold_s, spec.target);
          labels.push_back(Segment{spec.action, first, human.frames() - 1});
          if (k > 0 && steps[k - 1]->kind == PrimitiveKind::MoveTo) {
            const int reach_first = human.frames();
            Reach reach;
            reach.goal = steps[k - 1]->goal(scene);
            reach.target = steps[k - 1]->target;
            reach.grasp = reach.next_grasp = spec.target;
            human.move(reach);
            // A hand still where the reach ends moves no frame: no segment.
            if (human.frames() > reach_first)
              labels.push_back(Segment{steps[k - 1]->action, reach_first, human.frames() - 1});
          }
          first = human.frames();
          held = grasp();
        }
        break;
      }
      case PrimitiveKind::Release:
        human.open_up(next_grasp(k + 1));
        break;
    }
    human.still(profile.hold_s, next_grasp(k + 1));
    labels.push_back(Segment{spec.action, first, human.frames() - 1});
  }
  // Back to the end position, unlabelled (the paper's "Nothing").
  Reach back;
  back.goal = hand_position();
  back.way_back = true;
  human.move(back);
  human.still(profile.idle_s, -1);

  const auto& frames = human.recorded_frames();
  PoseTrack track = profile.motion == "humanlike"
                        ? camera_track(frames, recorded, entities_, fps_, humanlike_.hand,
                                       humanlike_.object, profile.style, scene, noise)
                        : gaussian_track(frames, recorded, noise);

  Recording rec;
  rec.meta.task = task_;
  rec.meta.participant = plan.participant;
  rec.meta.demo = plan.demo;
  rec.meta.fps = fps_;
  rec.meta.frames = track.frames();
  rec.meta.entities = entities_;
  rec.meta.profile = profile.name;
  rec.poses = std::move(track);
  rec.labels = std::move(labels);
  return rec;
}

PoseTrack SyntheticDemos::gaussian_track(const std::vector<std::vector<Eigen::Vector3d>>& frames,
                                         const RecordedColumns& recorded, Rng& noise) const {
  PoseTrack track = PoseTrack::missing(entities_, static_cast<int>(frames.size()), fps_);
  for (std::size_t e = 0; e < entities_.size(); ++e) {
    const double sd = recorded[e].first == Landmark::Object ? tracking_.object : tracking_.hand;
    int dropout = 0;
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const Eigen::Vector3d jitter = noise.normal3(sd);
      if (dropout == 0 && noise.chance(tracking_.dropout_probability))
        dropout = noise.integer(1, tracking_.dropout_max_frames);
      Pose pose;
      if (dropout > 0) {
        --dropout;  // missing: NaN position
      } else {
        pose.position = frames[f][e] + jitter;
      }
      track.set_pose(static_cast<int>(f), static_cast<int>(e), pose);
    }
  }
  return track;
}

std::vector<fs::path> SyntheticDemos::produce(const DemoRequest& request, Progress& progress) {
  if (request.out_dir.empty())
    throw InputError(where_, "synthetic_demos: the request has no output folder");
  const std::vector<DemoPlan> plans = plan_cohort(request);
  std::vector<fs::path> out;
  for (std::size_t k = 0; k < plans.size(); ++k) {
    const Recording rec = record(plans[k], demo_seed(request.seed, plans[k]));
    const fs::path dir = request.out_dir / rec.id();
    rec.save(dir);
    out.push_back(dir);
    progress.update("demonstrations", static_cast<long>(k + 1), static_cast<long>(plans.size()));
  }
  return out;
}

}  // namespace ilbert::tabletop
