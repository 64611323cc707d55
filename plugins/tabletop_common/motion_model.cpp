// What both motion models share: the choice between them and how a frame is
// recorded (motion_model.hpp).
#include "tabletop_common/motion_model.hpp"

namespace ilbert::tabletop {

std::unique_ptr<HandMotion> make_motion(Scene& scene, const Profile& profile, Rng& rng, double fps,
                                        const Eigen::Vector3d& wrist_offset, double speed_factor,
                                        const RecordedColumns& recorded) {
  if (profile.motion == "humanlike")
    return make_humanlike_motion(scene, profile, rng, fps, wrist_offset, speed_factor, recorded);
  return make_primitive_motion(scene, profile, rng, fps, wrist_offset, speed_factor, recorded);
}

std::vector<Eigen::Vector3d> recorded_row(const Scene& scene, const RecordedColumns& columns,
                                          const Eigen::Vector3d& tcp, const Eigen::Vector3d& wrist,
                                          const Eigen::Vector3d& finger_axis, double aperture) {
  std::vector<Eigen::Vector3d> row(columns.size());
  for (std::size_t i = 0; i < columns.size(); ++i) {
    switch (columns[i].first) {
      case Landmark::Object:
        row[i] = scene.pose(columns[i].second).position;
        break;
      case Landmark::Wrist:
        row[i] = wrist;
        break;
      case Landmark::Thumb:
        row[i] = tcp + finger_axis * (aperture / 2.0);
        break;
      case Landmark::Index:
        row[i] = tcp - finger_axis * (aperture / 2.0);
        break;
    }
  }
  return row;
}

}  // namespace ilbert::tabletop
