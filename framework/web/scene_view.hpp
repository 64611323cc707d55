// The picture of the scene beside the question (docs/web.md): the
// simulator's latest state rendered by the framework's SceneRenderer through
// a fixed overview camera framed on the world, the entities labelled in the
// pipeline's words, as a PNG. The run thread only hands over poses (a copy
// under a short lock); a page's request renders, once per state, on its own
// HTTP thread, so rendering never delays the run or its events.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "ilbert/pipeline.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/scene_renderer.hpp"
#include "ilbert/trajectory.hpp"
#include "ilbert/world.hpp"
#include "words.hpp"

namespace ilbert::web {

class SceneView {
 public:
  /// The overview (50 degrees down, 480x360) and the side view where heights
  /// show (12 degrees down, 480x200): both from the robot's side of the table.
  enum class View { Overview, Side };

  /// Renders `world` in both views (noise, blur and clutter off).
  SceneView(const World& world, const Pipeline& pipeline, const Words& words);

  /// The entities' poses at `tick` (pipeline entities, any order): the state
  /// the next picture shows. Cheap; called on the run's thread.
  void update(long tick, const PoseFrame& frame);

  /// The learned motion the running action follows (ExecuteOptions::
  /// on_motion), drawn over both views as the hand's path ahead, in the
  /// frame of its target where the target is now; no points (a primitive,
  /// or no action running): none drawn. Called on the run's thread.
  void set_motion(const Trajectory& motion);

  struct Picture {
    std::string png;
    long tick = 0;     // of the state it shows
    long version = 0;  // of the state: each update() is a new one
  };
  /// The latest state as a labelled PNG, rendered only if it changed since
  /// the last picture (every page asking for one tick gets the same bytes).
  Picture picture(View view = View::Overview);

  /// Where each label goes: entity name, its words, and the world point its
  /// label points at (the top of its shape), for the states given.
  struct Label {
    std::string entity, text;
    Eigen::Vector3d anchor;
  };
  std::vector<Label> labels(const std::vector<EntityState>& states) const;

  const CameraIntrinsics& camera(View view = View::Overview) const {
    return views_[static_cast<int>(view)].renderer.camera();
  }

 private:
  const World& world_;
  const Words& words_;
  std::vector<std::string> entities_;  // pipeline order
  std::vector<std::string> hand_;      // pipeline hand landmarks
  std::string hand_label_;             // the one the hand's label points at
  struct Drawn {
    SceneRenderer renderer;
    Picture cached;
    bool valid = false;
  };
  std::vector<Drawn> views_;  // by View

  std::mutex state_mu_;  // the latest state (short holds only)
  std::vector<EntityState> states_;
  Trajectory motion_;
  long tick_ = 0, version_ = 0;

  std::mutex picture_mu_;  // one render at a time; the caches
};

}  // namespace ilbert::web
