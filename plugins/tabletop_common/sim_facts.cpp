// Facts of the tabletop state for simulated teachers (Backend::facts): what a
// person at the table sees, computed from object and hand poses and the
// objects' shapes only, never from the robot's primitives (their goals are
// the robot's internals, and a teacher reading them would approve every
// deviation of the robot). Generic predicates only; which action they call
// for is the teacher's params' business (pipelines/trash_disposal.yaml).
#include <cmath>

#include "tabletop_common/sim_backend.hpp"

namespace ilbert::tabletop {

namespace {
// Resting on a support: bottom within this height above the support's top.
constexpr double kOnTolerance = 0.015;
// near:A:B: A within a finger's width (3 cm) of B's surface (bounding box):
// "the hand is at the trash", "block B is right at block A".
constexpr double kNear = 0.03;
// over:A:B: A's centre (the hand: its grasp point) over B's footprint, A's
// bottom not below B's top. above:A:B: over, and A's bottom at most a hand's
// length (15 cm) higher than B's top: "the hand is right above the trash".
// clear_over:A:B: over, and all of A's footprint over B's opening (inside a
// hollow B's walls): "the trash is above the can's opening".
constexpr double kAbove = 0.15;
// A bottom this far below a top still counts as at its height (resting).
constexpr double kSlack = 1e-3;

/// Distance between two axis-aligned boxes (0 if they overlap).
double box_distance(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  const Eigen::Vector3d gap =
      (a.min() - b.max()).cwiseMax(b.min() - a.max()).cwiseMax(Eigen::Vector3d::Zero());
  return gap.norm();
}

/// A's reference point (xy) over B's footprint, A's bottom not below B's top.
bool over(const Eigen::Vector3d& ref, double bottom, const Eigen::AlignedBox3d& b) {
  return ref.x() >= b.min().x() && ref.x() <= b.max().x() && ref.y() >= b.min().y() &&
         ref.y() <= b.max().y() && bottom >= b.max().z() - kSlack;
}
/// A point (xy) over the opening of B (inside its walls): a circle for a
/// cylinder, else B's bounding box, shrunk by the wall of a hollow B.
bool over_opening(const Eigen::Vector3d& p, const Shape& shape, const Eigen::Vector3d& centre,
                  const Eigen::AlignedBox3d& b) {
  const double wall = shape.hollow ? shape.wall : 0.0;
  if (shape.kind == Shape::Kind::Cylinder)
    return (p - centre).head<2>().norm() <= shape.radius - wall;
  return p.x() >= b.min().x() + wall && p.x() <= b.max().x() - wall &&
         p.y() >= b.min().y() + wall && p.y() <= b.max().y() - wall;
}
}  // namespace

std::vector<std::string> SimTabletop::facts() const {
  std::vector<std::string> out;
  if (!scene_) return out;
  const Scene& s = *scene_;
  const auto& objects = s.model().objects();
  const int held = s.held();
  if (held >= 0) out.push_back("held:" + objects[held].name);
  if (s.gap() >= 0.9 * s.model().gripper().stroke) out.push_back("open");
  // The relations of `a` (a movable object's box, or the hand's grasp point
  // as a point box) to every object with a shape.
  auto relations = [&](const std::string& a, int self, const Eigen::Vector3d& ref,
                       const Eigen::AlignedBox3d& box) {
    for (size_t j = 0; j < objects.size(); ++j) {
      if (static_cast<int>(j) == self || !objects[j].shape) continue;
      const Eigen::AlignedBox3d bj = objects[j].shape->bounds(s.pose(static_cast<int>(j)));
      const std::string pair = a + ":" + objects[j].name;
      if (box_distance(box, bj) <= kNear) out.push_back("near:" + pair);
      if (!over(ref, box.min().z(), bj)) continue;
      out.push_back("over:" + pair);
      if (box.min().z() <= bj.max().z() + kAbove) out.push_back("above:" + pair);
      // clear_over: all of A's footprint over B's opening (it drops in clean).
      const Shape& sj = objects[j].shape->shape();
      const Eigen::Vector3d cj = s.pose(static_cast<int>(j)).position + sj.offset;
      bool clear = true;
      for (double x : {box.min().x(), box.max().x()})
        for (double y : {box.min().y(), box.max().y()})
          clear = clear && over_opening(Eigen::Vector3d(x, y, 0), sj, cj, bj);
      if (clear) out.push_back("clear_over:" + pair);
    }
  };
  relations("hand", -1, s.tcp(), Eigen::AlignedBox3d(s.tcp(), s.tcp()));
  for (size_t i = 0; i < objects.size(); ++i) {
    if (!objects[i].shape || objects[i].fixture) continue;
    const Pose& pi = s.pose(static_cast<int>(i));
    const Eigen::AlignedBox3d bi = objects[i].shape->bounds(pi);
    relations(objects[i].name, static_cast<int>(i), pi.position, bi);
    if (static_cast<int>(i) == held) continue;
    for (size_t j = 0; j < objects.size(); ++j) {
      if (i == j || !objects[j].shape) continue;
      const Pose& pj = s.pose(static_cast<int>(j));
      if (objects[j].shape->shape().hollow && objects[j].shape->contains(pj, pi.position))
        out.push_back("in:" + objects[i].name + ":" + objects[j].name);
      const Eigen::AlignedBox3d bj = objects[j].shape->bounds(pj);
      const bool resting =
          bi.min().z() >= bj.max().z() - kSlack && bi.min().z() <= bj.max().z() + kOnTolerance;
      if (resting && over(pi.position, bi.min().z(), bj) && !s.falling(static_cast<int>(i)))
        out.push_back("on:" + objects[i].name + ":" + objects[j].name);
    }
  }
  return out;
}

}  // namespace ilbert::tabletop
