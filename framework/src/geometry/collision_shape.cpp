// CollisionShape: a Shape turned into one or more FCL geometries.
//
// Solid primitives map one to one onto FCL (FCL's cylinder axis is z, like
// ours). A hollow container is built from parts, its bottom and its walls, so
// that a falling object can come to rest inside it; a hollow cylinder's wall
// is a ring of boxes.
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "ilbert/error.hpp"
#include "ilbert/geometry.hpp"

namespace ilbert {
namespace {

// Wall segments of a hollow cylinder. 24 keeps the polygon within 0.9 % of
// the radius, far below the tracking noise the features see.
constexpr int kHollowCylinderSegments = 24;

struct Part {
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();  // in the entity frame
};

Eigen::Isometry3d to_isometry(const Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = pose.orientation.normalized().toRotationMatrix();
  t.translation() = pose.position;
  return t;
}

Eigen::Isometry3d translation(const Eigen::Vector3d& v) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = v;
  return t;
}

std::shared_ptr<fcl::CollisionGeometryd> box(const Eigen::Vector3d& size) {
  return std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
}

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<fcl::Triangle> triangles;
};

// Wavefront OBJ, the subset every exporter writes: `v x y z` and polygon
// faces `f a b c ...` (1-based or negative indices, `a/t/n` allowed).
Mesh read_obj(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(SourceLocation{file.string(), 0, 0}, "cannot open mesh file");
  Mesh mesh;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::istringstream row(line);
    std::string tag;
    row >> tag;
    if (tag == "v") {
      Eigen::Vector3d v;
      if (!(row >> v.x() >> v.y() >> v.z()))
        throw InputError(SourceLocation{file.string(), line_number, 1}, "vertex needs x y z");
      mesh.vertices.push_back(v);
    } else if (tag == "f") {
      std::vector<int> face;
      std::string corner;
      while (row >> corner) {
        int index = std::stoi(corner.substr(0, corner.find('/')));
        index = index < 0 ? static_cast<int>(mesh.vertices.size()) + index : index - 1;
        if (index < 0 || index >= static_cast<int>(mesh.vertices.size()))
          throw InputError(SourceLocation{file.string(), line_number, 1},
                           "face refers to a vertex not defined before it");
        face.push_back(index);
      }
      if (face.size() < 3)
        throw InputError(SourceLocation{file.string(), line_number, 1}, "face needs 3 vertices");
      for (std::size_t k = 1; k + 1 < face.size(); ++k)  // fan triangulation
        mesh.triangles.emplace_back(face[0], face[k], face[k + 1]);
    }
  }
  if (mesh.triangles.empty())
    throw InputError(SourceLocation{file.string(), 0, 0}, "mesh has no faces");
  return mesh;
}

}  // namespace

struct CollisionShape::Impl {
  Shape shape;
  std::vector<Part> parts;
  // The solid outer volume in the entity frame, for containment and extents:
  // half extents for boxes and meshes (mesh: of its bounding box, centred at
  // mesh_centre), radius/height for cylinders and spheres.
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  Eigen::Vector3d mesh_centre = Eigen::Vector3d::Zero();
};

CollisionShape::CollisionShape(const Shape& shape) {
  auto impl = std::make_shared<Impl>();
  impl->shape = shape;
  const Eigen::Isometry3d centre = translation(shape.offset);
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  switch (shape.kind) {
    case Shape::Kind::Box: {
      if (!positive(shape.size.minCoeff()))
        throw LogicError("CollisionShape: box sizes must be positive");
      impl->half_extents = shape.size / 2.0;
      if (!shape.hollow) {
        impl->parts.push_back({box(shape.size), centre});
        break;
      }
      const double w = shape.wall;
      const Eigen::Vector3d s = shape.size;
      if (!positive(w) || 2.0 * w >= std::min(s.x(), s.y()) || w >= s.z())
        throw LogicError("CollisionShape: wall must be positive and thinner than the box");
      // Bottom, then the four walls (x walls span the full y depth).
      impl->parts.push_back(
          {box({s.x(), s.y(), w}), centre * translation({0, 0, -s.z() / 2 + w / 2})});
      for (double side : {-1.0, 1.0}) {
        impl->parts.push_back(
            {box({w, s.y(), s.z()}), centre * translation({side * (s.x() / 2 - w / 2), 0, 0})});
        impl->parts.push_back({box({s.x() - 2 * w, w, s.z()}),
                               centre * translation({0, side * (s.y() / 2 - w / 2), 0})});
      }
      break;
    }
    case Shape::Kind::Cylinder: {
      if (!positive(shape.radius) || !positive(shape.height))
        throw LogicError("CollisionShape: cylinder radius and height must be positive");
      impl->half_extents = {shape.radius, shape.radius, shape.height / 2};
      if (!shape.hollow) {
        impl->parts.push_back(
            {std::make_shared<fcl::Cylinderd>(shape.radius, shape.height), centre});
        break;
      }
      const double w = shape.wall, r = shape.radius, h = shape.height;
      if (!positive(w) || w >= r || w >= h)
        throw LogicError("CollisionShape: wall must be positive and thinner than the cylinder");
      impl->parts.push_back(
          {std::make_shared<fcl::Cylinderd>(r, w), centre * translation({0, 0, -h / 2 + w / 2})});
      // Boxes tangent to the circle, long enough to close the polygon.
      const double chord = 2.0 * r * std::tan(std::numbers::pi / kHollowCylinderSegments);
      for (int k = 0; k < kHollowCylinderSegments; ++k) {
        const double angle = 2.0 * std::numbers::pi * k / kHollowCylinderSegments;
        Eigen::Isometry3d t = centre;
        t.rotate(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
        t.translate(Eigen::Vector3d(r - w / 2, 0, 0));
        impl->parts.push_back({box({w, chord, h}), t});
      }
      break;
    }
    case Shape::Kind::Sphere: {
      if (!positive(shape.radius))
        throw LogicError("CollisionShape: sphere radius must be positive");
      impl->half_extents = Eigen::Vector3d::Constant(shape.radius);
      impl->parts.push_back({std::make_shared<fcl::Sphered>(shape.radius), centre});
      break;
    }
    case Shape::Kind::Mesh: {
      Mesh mesh = read_obj(shape.mesh);
      Eigen::AlignedBox3d box_bounds;
      for (const auto& v : mesh.vertices) box_bounds.extend(v);
      impl->half_extents = box_bounds.sizes() / 2.0;
      impl->mesh_centre = box_bounds.center();
      auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      model->beginModel();
      model->addSubModel(mesh.vertices, mesh.triangles);
      model->endModel();
      impl->parts.push_back({model, centre});
      break;
    }
  }
  for (auto& part : impl->parts) part.geometry->computeLocalAABB();
  impl_ = std::move(impl);
}

CollisionShape::~CollisionShape() = default;
CollisionShape::CollisionShape(const CollisionShape&) = default;
CollisionShape& CollisionShape::operator=(const CollisionShape&) = default;
CollisionShape::CollisionShape(CollisionShape&&) noexcept = default;
CollisionShape& CollisionShape::operator=(CollisionShape&&) noexcept = default;

const Shape& CollisionShape::shape() const { return impl_->shape; }

bool CollisionShape::collides(const Pose& self, const CollisionShape& other,
                              const Pose& other_pose) const {
  const Eigen::Isometry3d a = to_isometry(self), b = to_isometry(other_pose);
  fcl::CollisionRequestd request;
  request.gjk_solver_type = fcl::GST_INDEP;  // as in clearance(): one solver for both
  for (const auto& pa : impl_->parts) {
    const fcl::Transform3d ta = a * pa.local;
    for (const auto& pb : other.impl_->parts) {
      fcl::CollisionResultd result;
      if (fcl::collide(pa.geometry.get(), ta, pb.geometry.get(), b * pb.local, request, result) > 0)
        return true;
    }
  }
  return false;
}

double CollisionShape::clearance(const Pose& self, const CollisionShape& other,
                                 const Pose& other_pose) const {
  const Eigen::Isometry3d a = to_isometry(self), b = to_isometry(other_pose);
  double best = std::numeric_limits<double>::infinity();
  double deepest = 0.0;
  bool touching = false;
  fcl::CollisionRequestd contact_request(1, true);  // one contact, with its depth
  contact_request.gjk_solver_type = fcl::GST_INDEP;
  // FCL 0.7's default libccd GJK is off by centimetres for some box pairs
  // (and not symmetric); its own GJK is exact for the primitives used here.
  fcl::DistanceRequestd distance_request;
  distance_request.gjk_solver_type = fcl::GST_INDEP;
  for (const auto& pa : impl_->parts) {
    const fcl::Transform3d ta = a * pa.local;
    for (const auto& pb : other.impl_->parts) {
      const fcl::Transform3d tb = b * pb.local;
      fcl::CollisionResultd contact;
      if (fcl::collide(pa.geometry.get(), ta, pb.geometry.get(), tb, contact_request, contact) >
          0) {
        touching = true;
        for (std::size_t k = 0; k < contact.numContacts(); ++k)
          deepest = std::max(deepest, contact.getContact(k).penetration_depth);
        continue;
      }
      if (touching) continue;  // the answer is <= 0 now; distances don't matter
      fcl::DistanceResultd distance;
      fcl::distance(pa.geometry.get(), ta, pb.geometry.get(), tb, distance_request, distance);
      best = std::min(best, std::max(0.0, distance.min_distance));
    }
  }
  return touching ? -deepest : best;
}

bool CollisionShape::contains(const Pose& self, const Eigen::Vector3d& point) const {
  if (!self.valid() || !point.allFinite()) return false;
  const Eigen::Vector3d local =
      self.orientation.normalized().conjugate() * (point - self.position) - impl_->shape.offset;
  const Eigen::Vector3d& h = impl_->half_extents;
  switch (impl_->shape.kind) {
    case Shape::Kind::Box:
      return (local.cwiseAbs() - h).maxCoeff() <= 0.0;
    case Shape::Kind::Cylinder:
      return local.head<2>().squaredNorm() <= h.x() * h.x() && std::abs(local.z()) <= h.z();
    case Shape::Kind::Sphere:
      return local.squaredNorm() <= h.x() * h.x();
    case Shape::Kind::Mesh:
      return ((local - impl_->mesh_centre).cwiseAbs() - h).maxCoeff() <= 0.0;
  }
  return false;
}

double CollisionShape::extent_along(const Pose& self, const Eigen::Vector3d& axis) const {
  // The axis in the entity frame; the support extents of the solid volume.
  const Eigen::Vector3d a = self.orientation.normalized().conjugate() * axis.normalized();
  const Eigen::Vector3d& h = impl_->half_extents;
  switch (impl_->shape.kind) {
    case Shape::Kind::Box:
    case Shape::Kind::Mesh:
      return 2.0 * a.cwiseAbs().dot(h);
    case Shape::Kind::Cylinder: {
      const double axial = std::abs(a.z());
      return 2.0 * (h.x() * std::sqrt(std::max(0.0, 1.0 - axial * axial)) + h.z() * axial);
    }
    case Shape::Kind::Sphere:
      return 2.0 * h.x();
  }
  return 0.0;
}

Eigen::AlignedBox3d CollisionShape::bounds(const Pose& self) const {
  Eigen::Vector3d centre_local = impl_->shape.offset;
  if (impl_->shape.kind == Shape::Kind::Mesh) centre_local += impl_->mesh_centre;
  const Eigen::Vector3d centre = self.position + self.orientation.normalized() * centre_local;
  Eigen::Vector3d half;
  for (int i = 0; i < 3; ++i) half[i] = extent_along(self, Eigen::Vector3d::Unit(i)) / 2.0;
  return Eigen::AlignedBox3d(centre - half, centre + half);
}

double drop_distance(const CollisionShape& moving, const Pose& pose,
                     std::span<const PlacedShape> obstacles, double max_drop, double step,
                     double resolution) {
  if (max_drop <= 0.0) return 0.0;
  // Only obstacles whose box meets the column the shape sweeps can stop it.
  Eigen::AlignedBox3d swept = moving.bounds(pose);
  swept.min().z() -= max_drop;
  std::vector<const PlacedShape*> near;
  for (const auto& obstacle : obstacles)
    if (obstacle.shape && obstacle.shape->bounds(obstacle.pose).intersects(swept))
      near.push_back(&obstacle);
  auto blocked = [&](double drop) {
    Pose trial = pose;
    trial.position.z() -= drop;
    for (const auto* obstacle : near)
      if (moving.collides(trial, *obstacle->shape, obstacle->pose)) return true;
    return false;
  };
  if (near.empty()) return max_drop;
  if (blocked(0.0)) return 0.0;
  step = std::max(step, resolution);
  double free = 0.0;
  while (free < max_drop) {
    const double next = std::min(max_drop, free + step);
    if (!blocked(next)) {
      free = next;
      continue;
    }
    double hit = next;  // bisect [free, hit] down to the resolution
    while (hit - free > resolution) {
      const double mid = 0.5 * (free + hit);
      (blocked(mid) ? hit : free) = mid;
    }
    return free;
  }
  return max_drop;
}

}  // namespace ilbert
