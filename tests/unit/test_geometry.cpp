// CollisionShape: clearance, contact, containment and falling onto contact.
#include <catch2/catch.hpp>

#include "ilbert/geometry.hpp"
#include "support/test_util.hpp"

using namespace ilbert;

namespace {

Shape box(double x, double y, double z) {
  Shape s;
  s.kind = Shape::Kind::Box;
  s.size = {x, y, z};
  return s;
}

Shape cylinder(double radius, double height, bool hollow = false) {
  Shape s;
  s.kind = Shape::Kind::Cylinder;
  s.radius = radius;
  s.height = height;
  s.hollow = hollow;
  return s;
}

Pose at(double x, double y, double z) {
  Pose p;
  p.position = {x, y, z};
  return p;
}

}  // namespace

TEST_CASE("clearance is the gap between surfaces, <= 0 when touching", "[geometry]") {
  const CollisionShape a(box(0.1, 0.1, 0.1)), b(box(0.2, 0.2, 0.2));
  CHECK(a.clearance(at(0, 0, 0), b, at(0.5, 0, 0)) == Approx(0.35).margin(1e-6));
  CHECK_FALSE(a.collides(at(0, 0, 0), b, at(0.5, 0, 0)));
  CHECK(a.clearance(at(0, 0, 0), b, at(0.12, 0, 0)) <= 0.0);
  CHECK(a.collides(at(0, 0, 0), b, at(0.12, 0, 0)));
  // Symmetric, and the shape's offset counts.
  CHECK(b.clearance(at(0.5, 0, 0), a, at(0, 0, 0)) == Approx(0.35).margin(1e-6));
  Shape shifted = box(0.1, 0.1, 0.1);
  shifted.offset = {0.1, 0, 0};
  CHECK(CollisionShape(shifted).clearance(at(0, 0, 0), b, at(0.5, 0, 0)) ==
        Approx(0.25).margin(1e-6));
}

TEST_CASE("a hollow container collides through its walls, not its opening", "[geometry]") {
  const CollisionShape can(cylinder(0.11, 0.28, true)), pack(box(0.06, 0.045, 0.10));
  const Pose can_pose = at(0, 0, 0.14);
  CHECK_FALSE(pack.collides(at(0, 0, 0.10), can, can_pose));  // inside, free
  CHECK(pack.collides(at(0.10, 0, 0.10), can, can_pose));     // through the wall
  CHECK(pack.collides(at(0, 0, 0.02), can, can_pose));        // through the bottom
  // Right above the wall (the segment at angle 0 is centred at r - wall/2).
  CHECK(pack.clearance(at(0.1075, 0, 0.50), can, can_pose) ==
        Approx(0.50 - 0.05 - 0.28).margin(1e-4));
  // Above the opening the nearest surface is the rim, off to the side.
  CHECK(pack.clearance(at(0, 0, 0.50), can, can_pose) > 0.17);
}

TEST_CASE("containment: inside the container's volume", "[geometry]") {
  const CollisionShape can(cylinder(0.11, 0.28, true));
  const Pose can_pose = at(0.45, -0.25, 0.14);
  CHECK(can.contains(can_pose, {0.45, -0.25, 0.05}));
  CHECK(can.contains(can_pose, {0.50, -0.20, 0.27}));
  CHECK_FALSE(can.contains(can_pose, {0.45, -0.25, 0.30}));  // above the rim
  CHECK_FALSE(can.contains(can_pose, {0.45, -0.10, 0.10}));  // beside it
  CHECK_FALSE(can.contains(can_pose, Eigen::Vector3d::Constant(std::nan(""))));
  const CollisionShape cube(box(0.2, 0.2, 0.2));
  Pose turned = at(0, 0, 0);
  turned.orientation = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ());
  CHECK(cube.contains(turned, {0.13, 0, 0}));  // a corner reaches 0.141 along x
  CHECK_FALSE(cube.contains(at(0, 0, 0), {0.13, 0, 0}));
}

TEST_CASE("bounds and extents follow the pose", "[geometry]") {
  const CollisionShape pack(box(0.06, 0.045, 0.10));
  const auto b = pack.bounds(at(1, 2, 3));
  CHECK(b.min().isApprox(Eigen::Vector3d(0.97, 1.9775, 2.95)));
  CHECK(pack.extent_along(at(0, 0, 0), Eigen::Vector3d::UnitY()) == Approx(0.045));
  Pose turned = at(0, 0, 0);
  turned.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  CHECK(pack.extent_along(turned, Eigen::Vector3d::UnitY()) == Approx(0.06));
  const CollisionShape lid(cylinder(0.12, 0.02));
  CHECK(lid.extent_along(at(0, 0, 0), Eigen::Vector3d::UnitX()) == Approx(0.24));
  CHECK(lid.extent_along(at(0, 0, 0), Eigen::Vector3d::UnitZ()) == Approx(0.02));
}

TEST_CASE("drop_distance: straight down onto contact, into containers, onto rims", "[geometry]") {
  const CollisionShape table(box(1.0, 1.0, 0.04)), pack(box(0.06, 0.045, 0.10));
  const CollisionShape can(cylinder(0.11, 0.28, true)), lid(cylinder(0.12, 0.02));
  const PlacedShape on_table[] = {{&table, at(0, 0, -0.02)}};
  const double resolution = 0.0005;

  // From 30 cm: lands on the table top (z = 0) within the resolution.
  double d = drop_distance(pack, at(0, 0, 0.35), on_table, 1.0, 0.01, resolution);
  CHECK(0.35 - d - 0.05 == Approx(0.0).margin(resolution));
  // Limited by max_drop when nothing is in reach.
  CHECK(drop_distance(pack, at(0, 0, 0.35), on_table, 0.1, 0.01, resolution) == Approx(0.1));
  // Already touching: no drop.
  CHECK(drop_distance(pack, at(0, 0, 0.049), on_table, 1.0, 0.01, resolution) == 0.0);

  const PlacedShape scene[] = {{&table, at(0, 0, -0.02)}, {&can, at(0.4, 0, 0.14)}};
  // Into the open can: rests on its bottom (wall 5 mm), not on the rim.
  d = drop_distance(pack, at(0.4, 0, 0.45), scene, 1.0, 0.01, resolution);
  CHECK(0.45 - d == Approx(0.005 + 0.05).margin(resolution));
  CHECK(can.contains(at(0.4, 0, 0.14), Eigen::Vector3d(0.4, 0, 0.45 - d)));
  // The lid is wider than the opening: it rests on the rim.
  d = drop_distance(lid, at(0.4, 0, 0.45), scene, 1.0, 0.01, resolution);
  CHECK(0.45 - d == Approx(0.28 + 0.01).margin(resolution));
  // Beside the can: down to the table.
  d = drop_distance(pack, at(-0.2, 0, 0.45), scene, 1.0, 0.01, resolution);
  CHECK(0.45 - d == Approx(0.05).margin(resolution));
}

TEST_CASE("mesh shapes come from OBJ files", "[geometry]") {
  test::TempDir dir("mesh");
  // A 0.2 m cube centred at the origin.
  test::write_text(dir / "cube.obj",
                   "v -0.1 -0.1 -0.1\nv 0.1 -0.1 -0.1\nv 0.1 0.1 -0.1\nv -0.1 0.1 -0.1\n"
                   "v -0.1 -0.1 0.1\nv 0.1 -0.1 0.1\nv 0.1 0.1 0.1\nv -0.1 0.1 0.1\n"
                   "f 1 2 3 4\nf 5 8 7 6\nf 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 5 1 4 8\n");
  Shape s;
  s.kind = Shape::Kind::Mesh;
  s.mesh = dir / "cube.obj";
  const CollisionShape mesh(s), pebble(box(0.02, 0.02, 0.02));
  CHECK(mesh.bounds(at(0, 0, 0)).sizes().isApprox(Eigen::Vector3d::Constant(0.2)));
  CHECK(mesh.collides(at(0, 0, 0), pebble, at(0.1, 0, 0)));
  CHECK(mesh.clearance(at(0, 0, 0), pebble, at(0.3, 0, 0)) == Approx(0.19).margin(1e-4));
  CHECK(mesh.contains(at(0, 0, 0), {0.05, 0.05, 0.05}));

  test::write_text(dir / "broken.obj", "v 0 0 0\nf 1 2 3\n");
  s.mesh = dir / "broken.obj";
  try {
    CollisionShape broken(s);
    FAIL("a face referring to missing vertices must be rejected");
  } catch (const InputError& e) {
    CHECK(e.where().line == 2);
  }
}
