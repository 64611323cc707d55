// Recording folders and feature computation.
#include <catch2/catch.hpp>
#include <cmath>

#include "ilbert/features.hpp"
#include "ilbert/recording.hpp"
#include "support/test_util.hpp"

using namespace ilbert;

namespace {
Recording two_entity_recording(int frames) {
  Recording r;
  r.meta.task = "reach";
  r.meta.participant = "p01";
  r.meta.demo = 2;
  r.meta.fps = 30;
  r.meta.frames = frames;
  r.meta.entities = {"cube", "hand.wrist"};
  r.poses = PoseTrack::missing(r.meta.entities, frames, 30);
  for (int f = 0; f < frames; ++f) {
    Pose cube, hand;
    cube.position = {0.5, 0.0, 0.1};
    hand.position = {0.5 - 0.01 * f, 0.0, 0.1 + 0.02 * f};
    r.poses->set_pose(f, 0, cube);
    if (f != 3) r.poses->set_pose(f, 1, hand);  // a dropout at frame 3
  }
  r.labels = Segmentation{{"reach_cube", 0, frames - 2}};
  return r;
}

FeatureSpec spec(std::string name, std::string kind, std::vector<std::string> of, int smooth = 1) {
  FeatureSpec f;
  f.name = std::move(name);
  f.kind = std::move(kind);
  f.of = std::move(of);
  f.smooth = smooth;
  return f;
}
}  // namespace

TEST_CASE("a recording survives save and load, missing poses stay missing", "[recording]") {
  test::TempDir dir("rec");
  Recording r = two_entity_recording(6);
  r.save(dir / "p01_d2");
  Recording back = Recording::load(dir / "p01_d2");
  CHECK(back.id() == "p01_d2");
  CHECK(back.meta.entities == r.meta.entities);
  REQUIRE(back.poses);
  CHECK(back.poses->frames() == 6);
  CHECK(back.poses->pose(2, 1).position.isApprox(r.poses->pose(2, 1).position));
  CHECK_FALSE(back.poses->pose(3, 1).valid());
  REQUIRE(back.labels);
  CHECK(*back.labels == *r.labels);
  CHECK(find_recordings(dir.path()) == std::vector<std::filesystem::path>{dir / "p01_d2"});
}

TEST_CASE("bad recording files name the file and line", "[recording]") {
  test::TempDir dir("rec-bad");
  two_entity_recording(6).save(dir / "r");
  test::write_text(
      dir / "r/poses.csv",
      "frame,entity,x,y,z,qx,qy,qz,qw\n0,cube,0.5,0,0.1,0,0,0,1\n1,cube,zero,0,0,0,0,0,1\n");
  CHECK_THROWS_WITH(Recording::load(dir / "r"),
                    Catch::Contains("poses.csv:3: column x: 'zero' is not a number"));
  test::write_text(dir / "r/poses.csv",
                   "frame,entity,x,y,z,qx,qy,qz,qw\n9,cube,0.5,0,0.1,0,0,0,1\n");
  CHECK_THROWS_WITH(Recording::load(dir / "r"),
                    Catch::Contains("poses.csv:2: frame 9 outside 0..5"));
  test::write_text(dir / "r/poses.csv",
                   "frame,entity,x,y,z,qx,qy,qz,qw\n0,sphere,0.5,0,0.1,0,0,0,1\n");
  CHECK_THROWS_WITH(Recording::load(dir / "r"),
                    Catch::Contains("entity 'sphere' is not listed in meta.yaml"));
  test::write_text(dir / "r/poses.csv", "frame,entity,x,y,z,qx,qy,qz,qw\n");
  test::write_text(dir / "r/labels.csv", "first,last,action\n0,3,a\n2,5,b\n");
  CHECK_THROWS_WITH(Recording::load(dir / "r"),
                    Catch::Contains("labels.csv:3: segment overlaps the previous one"));
  test::write_text(dir / "r/labels.csv", "first,last,action\n");
  test::write_text(dir / "r/meta.yaml",
                   "ilbert_recording: 1\ntask: reach\nparticipant: p\ndemo: 1\nfps: 30\nframes: "
                   "6\nentities: [cube]\ncolor: red\n");
  CHECK_THROWS_WITH(Recording::load(dir / "r"),
                    Catch::Contains("meta.yaml:8:1: unknown key 'color'"));
  test::write_text(dir / "r/meta.yaml", "ilbert_recording: 7\n");
  CHECK_THROWS_WITH(Recording::load(dir / "r"),
                    Catch::Contains("unknown recording format version 7"));
}

TEST_CASE("distance kinds and velocity are computed per frame", "[features]") {
  Recording r = two_entity_recording(6);
  FeatureComputer fc(
      {spec("d", "distance", {"hand.wrist", "cube"}),
       spec("dxy", "distance_xy", {"hand.wrist", "cube"}),
       spec("dz", "distance_z", {"hand.wrist", "cube"}), spec("v", "velocity", {"hand.wrist"})},
      r.meta.entities, nullptr);
  FeatureSeries s = fc.compute(*r.poses);
  REQUIRE(s.frames() == 6);
  CHECK(s.values(2, 0) == Approx(std::hypot(0.02, 0.04)));
  CHECK(s.values(2, 1) == Approx(0.02));
  CHECK(s.values(2, 2) == Approx(0.04));  // signed: the hand is above the cube
  CHECK(s.values(2, 3) == Approx(std::hypot(0.01, 0.02) * 30));
  CHECK(s.values(0, 3) == 0.0);
  CHECK(std::isnan(s.values(3, 0)));  // the dropout: missing, not zero
  CHECK(std::isnan(s.values(4, 3)));  // no velocity across a dropout
}

TEST_CASE("the moving average bridges short dropouts only", "[features]") {
  Eigen::MatrixXd v(7, 1);
  const double nan = std::nan("");
  v << 1, 2, nan, 4, nan, nan, nan;
  moving_average(v, 3);
  CHECK(v(0, 0) == Approx(1.5));
  CHECK(v(1, 0) == Approx(1.5));
  CHECK(v(2, 0) == Approx(3.0));  // bridged by its neighbours
  CHECK(v(3, 0) == Approx(4.0));
  CHECK(v(4, 0) == Approx(4.0));
  CHECK(std::isnan(v(5, 0)));  // a gap longer than the window stays missing
  CHECK(std::isnan(v(6, 0)));
}

TEST_CASE("a feature on an entity the poses lack is an input error", "[features]") {
  FeatureSpec f = spec("d", "distance", {"hand.wrist", "ghost"});
  f.where = SourceLocation{"p.yaml", 12, 7};
  CHECK_THROWS_WITH(FeatureComputer({f}, {"hand.wrist"}, nullptr),
                    Catch::Contains("p.yaml:12:7") && Catch::Contains("'ghost'"));
  FeatureSpec c = spec("in", "containment", {"hand.wrist", "hand.wrist"});
  CHECK_THROWS_WITH(FeatureComputer({c}, {"hand.wrist"}, nullptr),
                    Catch::Contains("needs a collision shape"));
}
