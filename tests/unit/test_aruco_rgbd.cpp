// aruco_rgbd on rendered RGB-D recordings whose ground truth is known: the
// accuracy bounds of issue 7 at the fast settings, the tracker's coverage
// under motion blur against a run without it, bad frames and landmark files.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aruco_rgbd/recording_frames.hpp"
#include "support/test_util.hpp"
#include "unit/aruco_rgbd_rig.hpp"

using namespace ilbert;

namespace {

const test::RgbdRig& rig() {
  static const test::RgbdRig r(test::source_dir());
  return r;
}

// The fastest stretch of a demonstration: the end of the grasp, the carry to
// the can, the release; 90 frames at 1280x720.
const test::RgbdClip& carry_clip(double exposure) {
  static std::map<double, test::RgbdClip> clips;
  if (!clips.count(exposure)) {
    rgbd::RenderSettings settings;
    settings.exposure = exposure;
    clips[exposure] = rig().clip(rig().demonstration(3), "move_to_trashcan", 20, 90, settings);
  }
  return clips[exposure];
}

// Writes a rendered clip as a recording folder.
void save_clip(const test::RgbdClip& clip, const CameraIntrinsics& camera,
               const std::filesystem::path& dir) {
  Recording rec;
  rec.meta.task = "trash_disposal";
  rec.meta.participant = "p01";
  rec.meta.demo = 1;
  rec.meta.frames = clip.truth.frames();
  rec.meta.entities = clip.truth.entities;
  rec.meta.camera = camera;
  rec.save(dir);
  std::filesystem::create_directories(dir / "color");
  std::filesystem::create_directories(dir / "depth");
  for (int f = 0; f < clip.truth.frames(); ++f) {
    cv::imwrite(rgbd::frame_path(dir, "color", f).string(), clip.color[f]);
    cv::imwrite(rgbd::frame_path(dir, "depth", f).string(), clip.depth[f]);
  }
}

}  // namespace

TEST_CASE("aruco_rgbd: positions within 1 cm median and 3 cm p95 of the truth at 1280x720",
          "[aruco_rgbd]") {
  const test::RgbdClip& clip = carry_clip(1.0 / 60.0);
  REQUIRE(clip.color.front().cols == 1280);
  const rgbd::ExtractorSettings fast;  // the defaults: regions, reduced-resolution search
  REQUIRE(fast.roi_search);
  const PoseTrack track = rig().extract(clip, fast, 5);
  for (const auto& entity : rig().entities) {
    const auto errors = test::position_errors(track, clip.truth, entity);
    INFO(entity << ": " << errors.size() << " frames, median " << test::quantile(errors, 0.5)
                << " m, p95 " << test::quantile(errors, 0.95) << " m");
    CHECK(test::coverage(track, entity) >= 0.98);
    CHECK(test::quantile(errors, 0.5) <= 0.01);
    CHECK(test::quantile(errors, 0.95) <= 0.03);
  }
}

TEST_CASE("aruco_rgbd: under motion blur the tracker keeps a position in over 98% of frames",
          "[aruco_rgbd]") {
  // A 1/30 s shutter: the carried trash and the hand smear too much for
  // ArUco in a good part of the carry.
  const test::RgbdClip& clip = carry_clip(1.0 / 30.0);
  rgbd::ExtractorSettings with_tracker, without;
  without.tracker = "none";
  std::vector<std::vector<rgbd::Source>> sources;
  const PoseTrack tracked = rig().extract(clip, with_tracker, 5, &sources);
  const PoseTrack bare = rig().extract(clip, without, 5);
  int tracker_frames = 0;
  for (const auto& frame : sources)
    for (auto s : frame) tracker_frames += s == rgbd::Source::Tracker ? 1 : 0;
  CHECK(tracker_frames > 30);  // the blur really defeats detection
  double worst_without = 1.0;
  for (const auto& entity : rig().entities) {
    const auto errors = test::position_errors(tracked, clip.truth, entity);
    INFO(entity << ": coverage " << test::coverage(tracked, entity) << " with tracker, "
                << test::coverage(bare, entity) << " without; p95 "
                << test::quantile(errors, 0.95));
    CHECK(test::coverage(tracked, entity) > 0.98);
    CHECK(test::coverage(tracked, entity) >= test::coverage(bare, entity));
    CHECK(test::quantile(errors, 0.5) <= 0.01);
    CHECK(test::quantile(errors, 0.95) <= 0.03);
    worst_without = std::min(worst_without, test::coverage(bare, entity));
  }
  CHECK(worst_without < 0.9);
}

TEST_CASE("aruco_rgbd: orientations from the markers, and offsets turned with them on request",
          "[aruco_rgbd]") {
  // The trash turned 30 degrees about the vertical, the lid 50 degrees the
  // other way and tipped 15 degrees: the lid's marker sits 6 cm off its centre,
  // so without turn_offset the lid is placed ~5 cm off.
  const Eigen::Quaterniond trash_q(Eigen::AngleAxisd(30 * M_PI / 180, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond lid_q(Eigen::AngleAxisd(-50 * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(15 * M_PI / 180, Eigen::Vector3d::UnitX()));
  auto turn = [&](PoseTrack& truth) {
    for (int f = 0; f < truth.frames(); ++f)
      for (const auto& [name, q] : {std::pair{"trash", trash_q}, std::pair{"lid", lid_q}}) {
        const int e = truth.entity_index(name);
        Pose p = truth.pose(f, e);
        p.orientation = q;
        truth.set_pose(f, e, p);
      }
  };
  rgbd::RenderSettings settings;
  const test::RgbdClip clip =
      rig().clip(rig().demonstration(3), "move_to_trash", 10, 40, settings, 7, turn);
  rgbd::ExtractorSettings turned, unturned, world_only;
  turned.turn_offset = true;
  world_only.measure_orientation = false;
  const PoseTrack track = rig().extract(clip, turned, 5);
  const PoseTrack world = rig().extract(clip, unturned, 5);
  const PoseTrack fixed = rig().extract(clip, world_only, 5);
  for (const char* entity : {"trash", "lid"}) {
    const auto angles = test::orientation_errors(track, clip.truth, entity);
    const auto errors = test::position_errors(track, clip.truth, entity);
    INFO(entity << ": orientation median " << test::quantile(angles, 0.5) << " deg, p95 "
                << test::quantile(angles, 0.95) << "; position median "
                << test::quantile(errors, 0.5) << " m");
    CHECK(test::coverage(track, entity) >= 0.98);
    CHECK(test::quantile(angles, 0.5) <= 3.0);
    CHECK(test::quantile(angles, 0.95) <= 8.0);
    CHECK(test::quantile(errors, 0.5) <= 0.01);
    CHECK(test::quantile(errors, 0.95) <= 0.03);
  }
  // Without turn_offset the orientation is still measured, the offset is not turned.
  CHECK(test::quantile(test::orientation_errors(world, clip.truth, "lid"), 0.5) <= 3.0);
  CHECK(test::quantile(test::position_errors(world, clip.truth, "lid"), 0.5) > 0.03);
  // orientation: world writes the world's: the turned lid is 52 degrees off.
  CHECK(test::quantile(test::orientation_errors(fixed, clip.truth, "lid"), 0.5) > 40.0);
  // A fixture keeps the world's orientation whatever its marker says.
  const int can = track.entity_index("trashcan");
  REQUIRE(test::coverage(track, "trashcan") >= 0.98);
  for (int f = 0; f < track.frames(); ++f)
    CHECK(track.pose(f, can).orientation.isApprox(
        rig().world.find("trashcan")->initial.orientation.normalized()));
}

TEST_CASE("aruco_rgbd: the moving average keeps missing frames missing", "[aruco_rgbd]") {
  PoseTrack t = PoseTrack::missing({"a"}, 7, 30);
  for (int f = 0; f < 7; ++f) {
    Pose p;
    p.position = {0.1 * f, 0, 0};
    if (f != 3) t.set_pose(f, 0, p);
  }
  rgbd::smooth_positions(t, 5);
  CHECK_FALSE(t.pose(3, 0).valid());
  // Frame 2 averages frames 0, 1, 2, 4 (3 is missing): (0 + 0.1 + 0.2 + 0.4) / 4.
  CHECK(t.pose(2, 0).position.x() == Approx(0.175));
  CHECK(t.pose(5, 0).position.x() == Approx((0.4 + 0.5 + 0.6) / 3));
}

TEST_CASE("aruco_rgbd: corrupt, missing and wrongly sized frames are missing, not fatal",
          "[aruco_rgbd]") {
  const test::RgbdRig half(test::source_dir(), 0.5);
  // A stray marker (id 9) the pipeline does not know sits on the can too.
  test::RgbdRig stray(test::source_dir(), 0.5);
  stray.markers.markers.push_back({"trashcan", 9, 0.05, {0.0, 0.16, 0.14}});
  rgbd::RenderSettings settings;
  settings.motion_blur = false;
  const test::RgbdClip clip = stray.clip(stray.demonstration(5), "move_to_trash", 0, 12, settings);
  test::TempDir dir("aruco_bad_frames");
  save_clip(clip, half.camera, dir.path());
  test::write_text(rgbd::frame_path(dir.path(), "color", 3), "not a png");
  std::filesystem::remove(rgbd::frame_path(dir.path(), "color", 7));
  cv::imwrite(rgbd::frame_path(dir.path(), "depth", 5).string(),
              cv::Mat(10, 10, CV_16UC1, cv::Scalar(800)));
  rgbd::ExtractionOptions options;
  options.markers = half.markers;
  options.smooth = 1;
  NoProgress progress;
  const Recording rec = Recording::load(dir.path());
  const rgbd::ExtractionResult r =
      rgbd::extract_recording(rec, half.entities, options, &half.world, progress);
  CHECK(r.bad_frames == 3);
  const int can = r.track.entity_index("trashcan");
  for (int f = 0; f < 12; ++f) {
    INFO("frame " << f);
    const bool bad = f == 3 || f == 5 || f == 7;
    CHECK(r.track.pose(f, can).valid() == !bad);
    if (bad)
      for (int e = 0; e < static_cast<int>(half.entities.size()); ++e)
        CHECK_FALSE(r.track.pose(f, e).valid());
    else
      CHECK((r.track.pose(f, can).position - clip.truth.pose(f, can).position).norm() < 0.01);
  }

  Recording no_camera = rec;
  no_camera.meta.camera.reset();
  CHECK_THROWS_AS(rgbd::extract_recording(no_camera, half.entities, options, &half.world, progress),
                  InputError);
}

TEST_CASE("aruco_rgbd: hand landmarks from a MediaPipe-style landmark file", "[aruco_rgbd]") {
  const test::RgbdRig half(test::source_dir(), 0.5);
  rgbd::RenderSettings settings;
  const test::RgbdClip clip = half.clip(half.demonstration(5), "grasp_trash", 5, 10, settings);
  test::TempDir dir("aruco_landmarks");
  save_clip(clip, half.camera, dir.path());
  const rgbd::PinholeCamera camera(half.camera);
  const std::map<std::string, std::string> names{
      {"WRIST", "hand.wrist"}, {"THUMB_TIP", "hand.thumb"}, {"INDEX_FINGER_TIP", "hand.index"}};
  rgbd::LandmarkFrames frames;
  for (int f = 0; f < clip.truth.frames(); ++f)
    for (const auto& [landmark, entity] : names)
      if (f != 4 || landmark != "WRIST")  // one landmark not found in one frame
        frames[f][landmark] =
            camera.to_camera(clip.truth.pose(f, clip.truth.entity_index(entity)).position);
  rgbd::write_landmark_csv(dir / "hand_landmarks.csv", frames);

  rgbd::ExtractionOptions options;
  for (const auto& m : half.markers.markers)  // objects by marker, the hand by the file
    if (m.entity.rfind("hand.", 0) != 0) options.markers.markers.push_back(m);
  options.markers.dictionary = half.markers.dictionary;
  options.landmarks_file = "hand_landmarks.csv";
  options.landmark_names = names;
  options.smooth = 1;
  NoProgress progress;
  const rgbd::ExtractionResult r = rgbd::extract_recording(
      Recording::load(dir.path()), half.entities, options, &half.world, progress);
  for (const auto& [landmark, entity] : names) {
    const int e = r.track.entity_index(entity);
    for (int f = 0; f < r.track.frames(); ++f) {
      INFO(entity << " frame " << f);
      if (f == 4 && landmark == "WRIST") {
        CHECK_FALSE(r.track.pose(f, e).valid());
        continue;
      }
      REQUIRE(r.track.pose(f, e).valid());
      CHECK((r.track.pose(f, e).position - clip.truth.pose(f, e).position).norm() < 1e-4);
    }
  }
  CHECK(r.coverage[r.track.entity_index("hand.thumb")].landmarks == r.track.frames());

  test::write_text(dir / "bad.csv", "frame,landmark,x,y,z\n0,WRIST,0.1,zero,0.3\n");
  try {
    rgbd::read_landmark_csv(dir / "bad.csv");
    FAIL("a bad row must throw");
  } catch (const InputError& e) {
    CHECK(e.where().line == 2);
    CHECK(std::string(e.what()).find("zero") != std::string::npos);
  }
}

TEST_CASE("ilbert extract writes the extracted pose track of a rendered recording",
          "[aruco_rgbd][cli]") {
  rgbd::RenderSettings settings;
  const test::RgbdClip clip = rig().clip(rig().demonstration(5), "move_to_trash", 10, 8, settings);
  test::TempDir dir("aruco_cli");
  save_clip(clip, rig().camera, dir / "rec");
  const auto result = test::run_cli(
      "extract " + (test::source_dir() / "pipelines/trash_disposal_rgbd.yaml").string() +
      " --recording " + (dir / "rec").string() + " --out " + (dir / "out").string() + " --json");
  INFO(result.err);
  REQUIRE(result.exit_code == 0);
  const Recording out = Recording::load(dir / "out");
  REQUIRE(out.poses);
  REQUIRE(out.meta.camera);
  CHECK(out.poses->frames() == 8);
  const int trash = out.poses->entity_index("trash");
  for (int f = 0; f < 8; ++f)
    CHECK((out.poses->pose(f, trash).position - clip.truth.pose(f, trash).position).norm() < 0.01);
  CHECK(nlohmann::json::parse(result.out)["recordings"][0]["coverage"]["trash"] == 1.0);
}
