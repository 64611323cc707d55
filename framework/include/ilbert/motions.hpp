// The kernel's side of learned motions: the demonstrated segments handed to
// a motion learner, and the trajectory an action follows at run time.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ilbert/action_model.hpp"
#include "ilbert/backend.hpp"
#include "ilbert/motion_learner.hpp"
#include "ilbert/pipeline.hpp"

namespace ilbert {

/// motions.yaml format version (`ilbert_motions:`).
inline constexpr int kMotionsVersion = 1;

/// The motion learners a model's motions name, by plugin name.
using MotionLearners = std::map<std::string, std::shared_ptr<const MotionLearner>>;

/// The segments of `demo` showing an action with motion key `key`
/// (ActionSpec::motion_key), each relative to its binding's frame entity:
/// per frame the hand landmark (or the `held` entity, LearnedMotion::held,
/// resolved by the action's binding) minus the frame entity's median
/// position over the segment (the start of the segment for an action without
/// a frame), and the finger aperture. Frames where it is not tracked are
/// filled in linearly; a segment with fewer than 2 tracked frames is left out.
std::vector<MotionSample> motion_samples(const Pipeline& pipeline, const Demonstration& demo,
                                         const std::string& key, const std::string& held = "");

/// What the hand carries in every segment of `demos` showing motion key
/// `key`, as LearnedMotion::held names it; empty if it carries nothing in
/// one of them or not the same. Carried: of the entities other than the
/// hand's landmarks and the frame, the one that travels furthest (over
/// 2 cm) while its offset from the hand varies by under a quarter of that.
std::string carried_entity(const Pipeline& pipeline, const std::vector<Demonstration>& demos,
                           const std::string& key);

/// What the hand lets go in every segment of `demos` showing motion key
/// `key`, as LearnedMotion::follows names it: the entity that the segment
/// just before each of them carried (carried_entity's rule over that
/// segment); empty if the action has a frame, if a segment has none before
/// it, or if one of them carried nothing or not the same.
std::string released_entity(const Pipeline& pipeline, const std::vector<Demonstration>& demos,
                            const std::string& key);

/// The motions of every pipeline action with a `motion:` that `demos` show,
/// one per motion key, learned by its plugin in `learners`. `previous` (the
/// motions learned so far): a key it holds is learned on from there (the
/// extra demonstrations of refinement); the keys no demo shows are kept as
/// they are. Returns every motion, `previous`'s order first.
std::vector<LearnedMotion> learn_motions(const Pipeline& pipeline,
                                         const std::vector<Demonstration>& demos,
                                         const MotionLearners& learners,
                                         const std::vector<LearnedMotion>& previous = {});

/// The motion `action` follows, or nullptr.
const LearnedMotion* find_motion(const std::vector<LearnedMotion>& motions,
                                 const ActionSpec& action);

/// The trajectory action `action` would follow now: its motion planned from
/// the hand's pose on `backend` relative to the frame entity (a carried
/// object's motion from the object's pose, and the hand kept at the offset
/// the robot holds it at now), time-scaled to
/// backend.motion_limits(), in the frame's coordinates (world coordinates
/// for an action without a frame; for one whose motion follows what it lets
/// go, LearnedMotion::follows, relative to where that entity is now, which
/// the trajectory then names as its frame). Throws ExecutionFault (backend)
/// if the hand, the frame or the followed entity is not observed.
Trajectory plan_motion(const Pipeline& pipeline, const ActionSpec& action,
                       const LearnedMotion& motion, const MotionLearner& learner,
                       const Backend& backend);

/// Starts pipeline action `b` on `backend`: along its learned motion when it
/// has one (in `motions`, with its learner in `learners`) and the backend
/// can follow, else its primitive. `planned` (if given) is set to the
/// motion it follows, with no points for a primitive. Throws LogicError if
/// the motion's learner is missing.
Status start_action(Backend& backend, int b, const Pipeline& pipeline,
                    const std::vector<LearnedMotion>& motions, const MotionLearners& learners,
                    Trajectory* planned = nullptr);

}  // namespace ilbert
