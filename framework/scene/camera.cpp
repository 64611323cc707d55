// The pinhole camera and the overview camera framed on a world's extent.
#include <algorithm>
#include <cmath>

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

Eigen::AlignedBox3d scene_extent(const World& world, double lift) {
  Eigen::AlignedBox3d box;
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
        box.extend(p);
        // What moves may be carried: lifted too (not the whole table's
        // height above it, which would only frame empty air).
        if (!e.fixture) box.extend(p + Eigen::Vector3d(0, 0, lift));
      }
  }
  if (box.isEmpty())
    box = Eigen::AlignedBox3d(Eigen::Vector3d(-0.5, -0.5, 0), Eigen::Vector3d(0.5, 0.5, lift));
  return box;
}

namespace {

// The image box the corners of `box` project to (principal point at 0, 0),
// or an empty one if a corner is behind the camera.
Eigen::AlignedBox2d projected(const CameraIntrinsics& in, const Eigen::AlignedBox3d& box) {
  const PinholeCamera camera(in);
  Eigen::AlignedBox2d out;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p =
        camera.to_camera(box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
    if (p.z() < 0.05) return {};
    out.extend(camera.project_camera(p));
  }
  return out;
}

// Whether the projection of `box` fits inside the image, `margin` from its edges.
bool fits(const CameraIntrinsics& in, const Eigen::AlignedBox3d& box, double margin) {
  const Eigen::AlignedBox2d b = projected(in, box);
  return !b.isEmpty() && b.sizes().x() <= (1 - 2 * margin) * in.width &&
         b.sizes().y() <= (1 - 2 * margin) * in.height;
}

}  // namespace

CameraIntrinsics overview_camera(const World& world, int width, int height, double pitch_deg,
                                 double margin) {
  const Eigen::AlignedBox3d box = scene_extent(world);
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
  while (!fits(at(hi), box, margin) && hi < 1e4) hi *= 2;
  for (int i = 0; i < 50; ++i) {
    const double mid = (lo + hi) / 2;
    (fits(at(mid), box, margin) ? hi : lo) = mid;
  }
  CameraIntrinsics out = at(hi);
  const Eigen::Vector2d middle = projected(out, box).center();
  out.cx = (width - 1) / 2.0 - middle.x();
  out.cy = (height - 1) / 2.0 - middle.y();
  return out;
}

}  // namespace ilbert
