// The pinhole camera and the overview camera framed on a world's extent.
#include <algorithm>
#include <cmath>
#include <vector>

#include "ilbert/scene_renderer.hpp"

namespace ilbert {

PinholeCamera::PinholeCamera(const CameraIntrinsics& intrinsics) : in_(intrinsics) {
  world_T_camera_ = Eigen::Isometry3d::Identity();
  world_T_camera_.linear() = intrinsics.orientation.normalized().toRotationMatrix();
  world_T_camera_.translation() = intrinsics.position;
  camera_T_world_ = world_T_camera_.inverse();
}

cv::Matx33d PinholeCamera::matrix() const {
  return {in_.fx, 0, in_.cx, 0, in_.fy, in_.cy, 0, 0, 1};
}

namespace {

// The corners of every shaped entity's box, at both ends of its
// randomisation range, and those of what is not a fixture also carried:
// `lift` above the top of the tallest thing (it is carried over that).
std::vector<Eigen::Vector3d> extent_points(const World& world, double lift) {
  std::vector<Eigen::Vector3d> points, movable;
  for (const auto& e : world.entities) {
    if (!e.shape || !e.initial.valid()) continue;
    const Shape& s = *e.shape;
    Eigen::Vector3d half;
    switch (s.kind) {
      case Shape::Kind::Box:
        half = s.size / 2;
        break;
      case Shape::Kind::Cylinder:
        half = {s.radius, s.radius, s.height / 2};
        break;
      case Shape::Kind::Sphere:
        half = Eigen::Vector3d::Constant(s.radius);
        break;
      case Shape::Kind::Mesh:
        half = Eigen::Vector3d::Constant(0.05);  // its size is in the file: a token box
        break;
    }
    const Eigen::Matrix3d r = e.initial.orientation.normalized().toRotationMatrix();
    // Both ends of the randomisation range: wherever a reset puts it.
    for (const Eigen::Vector3d& shift : {e.randomize_lo, e.randomize_hi})
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner(c & 1 ? half.x() : -half.x(), c & 2 ? half.y() : -half.y(),
                                     c & 4 ? half.z() : -half.z());
        const Eigen::Vector3d p = e.initial.position + shift + r * (s.offset + corner);
        points.push_back(p);
        if (!e.fixture) movable.push_back(p);
      }
  }
  // Only what moves is lifted: the whole table lifted would frame empty air.
  double top = -1e9;
  for (const auto& p : points) top = std::max(top, p.z());
  for (const auto& p : movable) points.emplace_back(p.x(), p.y(), top + lift);
  if (points.empty())
    for (int c = 0; c < 8; ++c)
      points.emplace_back(c & 1 ? 0.5 : -0.5, c & 2 ? 0.5 : -0.5, c & 4 ? lift : 0.0);
  return points;
}

}  // namespace

Eigen::AlignedBox3d scene_extent(const World& world, double lift) {
  Eigen::AlignedBox3d box;
  for (const auto& p : extent_points(world, lift)) box.extend(p);
  return box;
}

namespace {

// The image box `points` project to, or an empty one if one of them is
// behind the camera. (The points, not their bounding box: its corners high
// above the table's near edge would frame empty air.)
Eigen::AlignedBox2d projected(const CameraIntrinsics& in,
                              const std::vector<Eigen::Vector3d>& points) {
  const PinholeCamera camera(in);
  Eigen::AlignedBox2d out;
  for (const auto& w : points) {
    const Eigen::Vector3d p = camera.to_camera(w);
    if (p.z() < 0.05) return {};
    out.extend(camera.project_camera(p));
  }
  return out;
}

// Whether the projection of `points` fits inside the image, `margin` from its edges.
bool fits(const CameraIntrinsics& in, const std::vector<Eigen::Vector3d>& points, double margin) {
  const Eigen::AlignedBox2d b = projected(in, points);
  return !b.isEmpty() && b.sizes().x() <= (1 - 2 * margin) * in.width &&
         b.sizes().y() <= (1 - 2 * margin) * in.height;
}

}  // namespace

CameraIntrinsics overview_camera(const World& world, int width, int height, double pitch_deg,
                                 double margin, double lift) {
  const std::vector<Eigen::Vector3d> points = extent_points(world, lift);
  Eigen::AlignedBox3d box;
  for (const auto& p : points) box.extend(p);
  CameraIntrinsics in;
  in.width = width;
  in.height = height;
  // A 60 degree horizontal field of view: a person's view of a table, not a
  // fish eye; the distance does the framing.
  in.fx = in.fy = width / 2.0 / std::tan(30.0 * M_PI / 180.0);
  in.cx = in.cy = 0;  // set last: the extent's projection centred in the image
  const double pitch = pitch_deg * M_PI / 180.0;
  // Looking along +x (away from the robot) and down: image right = world -y,
  // as the robot sees the table; what is near is at the bottom.
  const Eigen::Vector3d forward(std::cos(pitch), 0, -std::sin(pitch));
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d r;
  r << right, down, forward;
  in.orientation = Eigen::Quaterniond(r).normalized();
  const Eigen::Vector3d target = box.center();
  // The nearest distance at which the extent fits (bisection: its image
  // only shrinks as the camera backs off along its axis), then the principal
  // point that centres it: the near edge of the table projects wider than
  // the far one, so the target's own pixel is not the middle of the picture.
  double lo = 0.05, hi = 1.0;
  auto at = [&](double distance) {
    CameraIntrinsics c = in;
    c.position = target - distance * forward;
    return c;
  };
  while (!fits(at(hi), points, margin) && hi < 1e4) hi *= 2;
  for (int i = 0; i < 50; ++i) {
    const double mid = (lo + hi) / 2;
    (fits(at(mid), points, margin) ? hi : lo) = mid;
  }
  CameraIntrinsics out = at(hi);
  const Eigen::Vector2d middle = projected(out, points).center();
  out.cx = (width - 1) / 2.0 - middle.x();
  out.cy = (height - 1) / 2.0 - middle.y();
  return out;
}

}  // namespace ilbert
