// Camera-like tracking of a humanlike demonstration (profiles.hpp
// CameraTracking): what MediaPipe and ArUco + CMT make of the true poses.
#pragma once

#include <string>
#include <vector>

#include "ilbert/recording.hpp"
#include "tabletop_common/motion_model.hpp"

namespace ilbert::tabletop {

/// The recorded track of `frames` (ground truth per recorded column) as the
/// camera sees it: hand landmarks lost together (in runs, and for
/// style.hand_lost_s at the start if style.hand_lost_at_start), each column
/// with jitter, a drifting bias and outliers; objects also lost when fast
/// (the last position held) and, once per demonstration with
/// occluded_misdetection, reported off while inside a hollow fixture of
/// `scene`. Draws only from `noise`.
PoseTrack camera_track(const std::vector<std::vector<Eigen::Vector3d>>& frames,
                       const RecordedColumns& recorded, const std::vector<std::string>& entities,
                       double fps, const CameraTracking& hand, const CameraTracking& object,
                       const HumanStyle& style, const Scene& scene, Rng& noise);

}  // namespace ilbert::tabletop
