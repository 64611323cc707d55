// Ground-truth facts of the tabletop state for simulated teachers
// (Backend::facts). Generic predicates only; which action they call for is
// the teacher's params' business (pipelines/trash_disposal.yaml).
#include <cmath>

#include "tabletop_common/sim_backend.hpp"

namespace ilbert::tabletop {

namespace {
// A move counts as done within this distance of its goal (well above the
// gripper's position tolerance, well below any distance between two goals).
constexpr double kAtTolerance = 0.02;
// Resting on a support: bottom within this height above the support's top.
constexpr double kOnTolerance = 0.015;
}  // namespace

std::vector<std::string> SimTabletop::facts() const {
  std::vector<std::string> out;
  if (!scene_) return out;
  const Scene& s = *scene_;
  const auto& objects = s.model().objects();
  const int held = s.held();
  if (held >= 0) out.push_back("held:" + objects[held].name);
  if (s.gap() >= 0.9 * s.model().gripper().stroke) out.push_back("open");
  for (size_t i = 0; i < objects.size(); ++i) {
    if (!objects[i].shape || objects[i].fixture || static_cast<int>(i) == held) continue;
    const Pose& pi = s.pose(static_cast<int>(i));
    const Eigen::AlignedBox3d bi = objects[i].shape->bounds(pi);
    for (size_t j = 0; j < objects.size(); ++j) {
      if (i == j || !objects[j].shape) continue;
      const Pose& pj = s.pose(static_cast<int>(j));
      if (objects[j].shape->shape().hollow && objects[j].shape->contains(pj, pi.position))
        out.push_back("in:" + objects[i].name + ":" + objects[j].name);
      const Eigen::AlignedBox3d bj = objects[j].shape->bounds(pj);
      const bool above =
          bi.min().z() >= bj.max().z() - 1e-3 && bi.min().z() <= bj.max().z() + kOnTolerance;
      const bool over = pi.position.x() >= bj.min().x() && pi.position.x() <= bj.max().x() &&
                        pi.position.y() >= bj.min().y() && pi.position.y() <= bj.max().y();
      if (above && over && !s.falling(static_cast<int>(i)))
        out.push_back("on:" + objects[i].name + ":" + objects[j].name);
    }
  }
  for (const auto& p : primitives_)
    if (p.kind == PrimitiveKind::MoveTo && (s.tcp() - p.goal(s)).norm() < kAtTolerance)
      out.push_back("at:" + p.action);
  return out;
}

}  // namespace ilbert::tabletop
