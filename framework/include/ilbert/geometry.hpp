// FCL-backed collision shapes for the world's entities. Backs the feature kinds
// clearance / contact / containment and the simulator's falling objects. FCL
// stays behind a pimpl: including this header pulls in Eigen only.
//
// Frames: a shape lives in its entity's frame (Shape::offset is its centre
// there); every query takes the entity's world Pose. Units are metres.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <span>

#include "ilbert/pose_track.hpp"
#include "ilbert/world.hpp"

namespace ilbert {

/// An immutable collision geometry built once from a Shape. Copies share the
/// FCL objects (cheap, thread-safe to query concurrently).
///
/// A hollow shape (Shape::hollow, a trashcan) is an open-topped container:
/// for collisions it is its walls and bottom (Shape::wall thick), for
/// containment it is its whole volume.
class CollisionShape {
 public:
  /// Builds the FCL geometry. Mesh shapes read Shape::mesh (Wavefront OBJ:
  /// `v x y z` and `f i j k ...` lines). Throws InputError for an unreadable
  /// mesh, LogicError for a non-positive size (World::load rejects those).
  explicit CollisionShape(const Shape& shape);
  ~CollisionShape();
  CollisionShape(const CollisionShape&);
  CollisionShape& operator=(const CollisionShape&);
  CollisionShape(CollisionShape&&) noexcept;
  CollisionShape& operator=(CollisionShape&&) noexcept;

  const Shape& shape() const;

  /// Smallest distance between the surfaces of this shape at `self` and
  /// `other` at `other_pose`: positive when apart, 0 or negative (minus the
  /// penetration depth where FCL can tell) when touching or overlapping.
  double clearance(const Pose& self, const CollisionShape& other, const Pose& other_pose) const;

  /// True if the two shapes touch or overlap (cheaper than clearance).
  bool collides(const Pose& self, const CollisionShape& other, const Pose& other_pose) const;

  /// True if `point` (world frame) lies inside the shape's volume; for a
  /// hollow container: inside the space it encloses, walls included. Meshes
  /// use their bounding box (documented approximation).
  bool contains(const Pose& self, const Eigen::Vector3d& point) const;

  /// World-frame axis-aligned bounding box at `self`.
  Eigen::AlignedBox3d bounds(const Pose& self) const;

  /// Full extent of the shape along the unit world direction `axis` at
  /// `self` (a box of size [a b c] unrotated along x: a). Grasp width.
  double extent_along(const Pose& self, const Eigen::Vector3d& axis) const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

/// A shape placed in the world: an obstacle for collision queries.
struct PlacedShape {
  const CollisionShape* shape = nullptr;
  Pose pose;
};

/// How far `moving` at `pose` can descend straight down (world -z) before it
/// touches one of `obstacles`, at most `max_drop`. Found by stepping at most
/// `step` at a time (so nothing thinner than the moving shape's height
/// minus `step` is tunnelled through) and bisecting the first colliding
/// step down to `resolution`. Returns 0 if it touches already.
double drop_distance(const CollisionShape& moving, const Pose& pose,
                     std::span<const PlacedShape> obstacles, double max_drop, double step,
                     double resolution);

}  // namespace ilbert
