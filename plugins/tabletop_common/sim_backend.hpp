// sim_tabletop: the embedded simulator backend. The world comes from the
// pipeline's world file; the task's actions run as the primitives of
// tabletop_common/primitives.hpp; deviations of a real robot and disturbances are
// params a scenario switches on (docs/simulator.md).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ilbert/backend.hpp"
#include "tabletop_common/primitives.hpp"
#include "tabletop_common/scene.hpp"

namespace ilbert::tabletop {

/// The params schema (kept here so tests can fill defaults as the kernel does).
extern const char* const kSimTabletopSchema;

/// A scripted change to the world during an episode (scenarios).
struct Disturbance {
  enum class Kind { TakeGrasped, DropGrasped, Move, PlaceOn };
  Kind kind = Kind::Move;
  int entity = -1;                    // move, place_on
  int support = -1;                   // place_on
  std::optional<Eigen::Vector3d> to;  // move, take_grasped (absent: its start position)
  std::string during;                 // action name; empty = by episode time
  SourceLocation during_where;        // where `during` was written
  double after_s = 0.0;               // after `during` started, or after reset
  double drop_height = 0.02;          // place_on: released this far above the top
};

/// hand.* names of the pipeline mapped onto the gripper (§4.3.3).
struct HandLandmarks {
  std::string wrist = "hand.wrist", thumb = "hand.thumb", index = "hand.index";
};

class SimTabletop : public Backend {
 public:
  SimTabletop() = default;

  void configure(const YAML::Node& params, const PluginContext& context) override;
  /// For tests and benches: a ready world model instead of the pipeline's.
  void configure_with(const YAML::Node& params, std::shared_ptr<const SceneModel> model,
                      const SourceLocation& where);

  void bind_actions(const std::vector<ActionSpec>& actions) override;
  void reset(std::uint64_t seed) override;
  /// The objects at the given positions (lifted by kRestLift, then settled
  /// onto what is below them), orientations as the world's; no disturbance
  /// fires at the start and observations carry no noise (a planning copy).
  bool reset_to(const PoseFrame& objects) override;
  /// A tracked rest position can lie a few millimetres inside its support.
  static constexpr double kRestLift = 0.01;
  PoseFrame observe(const std::vector<std::string>& entities) const override;
  Status start(int action) override;
  bool can_follow() const override { return true; }
  Status start_following(int action, const Trajectory& trajectory) override;
  MotionLimits motion_limits() const override;
  Status update(int action) override;
  void halt(int action) override;
  void step(double dt) override;
  double time() const override { return time_; }
  /// held:OBJ, open, in:OBJ:CONTAINER, on:OBJ:SUPPORT, near/over/above:A:B
  /// with A an object or `hand` (sim_facts.cpp): what a person at the table
  /// sees, from poses and shapes only; no primitive goal enters.
  std::vector<std::string> facts() const override;
  std::vector<std::string> disturbances() const override { return happened_; }

  const Scene& scene() const { return *scene_; }
  Scene& scene() { return *scene_; }
  const std::vector<PrimitiveSpec>& primitives() const { return primitives_; }
  /// Index of the running action, or -1.
  int active() const { return active_ ? active_index_ : -1; }

 private:
  void fire_due_disturbances();
  void apply(const Disturbance& d);

  std::shared_ptr<const SceneModel> model_;
  std::unique_ptr<Scene> scene_;
  YAML::Node params_;
  SourceLocation where_;
  HandLandmarks hand_;
  bool randomize_start_ = true;
  std::vector<StartOverride> start_;
  double observation_noise_ = 0.0;
  bool rehearsing_ = false;  // reset_to: a planning copy, exact observations
  std::vector<Disturbance> disturbances_;
  std::vector<char> fired_;
  std::vector<std::string> happened_;  // disturbances() since the last reset

  std::vector<PrimitiveSpec> primitives_;
  std::vector<Status> last_status_;
  std::vector<double> started_at_;  // last start time per action, NaN = never
  std::unique_ptr<RunningPrimitive> active_;
  int active_index_ = -1;
  double time_ = 0.0;
  mutable Rng noise_{0};
};

}  // namespace ilbert::tabletop
