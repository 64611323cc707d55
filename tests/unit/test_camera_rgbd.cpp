// ilbert record with camera_rgbd: a demonstration rendered by the project's
// renderer is written as a video file (colour, MJPG) and a 16-bit PNG
// sequence (depth), recorded from there through OpenCV's VideoCapture, and
// the recording goes through `ilbert extract` and `ilbert learn`.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "support/test_util.hpp"
#include "unit/aruco_rgbd_rig.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

TEST_CASE("ilbert record writes a recording from a video file that extract and learn accept",
          "[camera_rgbd]") {
  test::TempDir dir("record");
  const test::RgbdRig rig(test::source_dir(), 0.5);  // 640x360: a fast test
  Recording demo = rig.demonstration(1);
  demo.save(dir / "truth");  // its labels.csv: the take's annotation

  // The renderer's frames as a video file and a depth image sequence.
  const rgbd::RgbdRenderer renderer(rig.world, rig.markers, rig.camera, rgbd::RenderSettings{});
  cv::VideoWriter video((dir / "take.avi").string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                        30.0, cv::Size(rig.camera.width, rig.camera.height));
  REQUIRE(video.isOpened());
  video.set(cv::VIDEOWRITER_PROP_QUALITY, 100);
  fs::create_directories(dir / "depth");
  cv::RNG rng(3);
  const int frames = demo.poses->frames();
  for (int f = 0; f < frames; ++f) {
    cv::Mat c, d;
    renderer.render(rgbd::states_at(*demo.poses, f), rng, c, d);
    video.write(c);
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", f);
    cv::imwrite((dir / "depth" / name).string(), d);
  }
  video.release();

  // The rgbd pipeline with camera_rgbd as its demo source.
  YAML::Node p =
      YAML::LoadFile((test::source_dir() / "pipelines/trash_disposal_rgbd.yaml").string());
  p["world"] = (test::source_dir() / "pipelines/worlds/tabletop_trash.yaml").string();
  YAML::Node cam;
  cam["width"] = rig.camera.width;
  cam["height"] = rig.camera.height;
  cam["fx"] = rig.camera.fx;
  cam["fy"] = rig.camera.fy;
  cam["cx"] = rig.camera.cx;
  cam["cy"] = rig.camera.cy;
  for (int i = 0; i < 3; ++i) cam["position"].push_back(rig.camera.position[i]);
  const auto& q = rig.camera.orientation;
  for (double v : {q.x(), q.y(), q.z(), q.w()}) cam["orientation"].push_back(v);
  YAML::Node demos;
  demos["plugin"] = "camera_rgbd";
  demos["params"]["color"] = "take.avi";
  demos["params"]["depth"] = "depth/%06d.png";
  demos["params"]["labels"] = "truth/labels.csv";
  demos["params"]["camera"] = cam;
  p["stages"]["demos"] = demos;
  p["demonstrations"]["per_participant"] = 1;  // one take recorded here; learn asks for as many
  YAML::Emitter out;
  out << p;
  test::write_text(dir / "record.yaml", out.c_str());

  const std::string pipeline = (dir / "record.yaml").string();
  const auto rec = test::run_cli("--json record " + pipeline + " --out " + (dir / "rec").string());
  INFO(rec.err);
  REQUIRE(rec.exit_code == 0);
  const Recording recorded = Recording::load(dir / "rec" / "live_d1");
  CHECK(recorded.meta.frames == frames);
  CHECK(recorded.has_frames);
  REQUIRE(recorded.labels);
  CHECK(recorded.labels->size() == demo.labels->size());
  const cv::Mat depth =
      cv::imread((dir / "rec/live_d1/depth/000010.png").string(), cv::IMREAD_UNCHANGED);
  CHECK(depth.type() == CV_16UC1);  // millimetres survived VideoCapture

  const auto ext = test::run_cli("--json extract " + pipeline + " --recording " +
                                 (dir / "rec").string() + " --out " + (dir / "poses").string());
  INFO(ext.err);
  REQUIRE(ext.exit_code == 0);
  const auto summary = nlohmann::json::parse(ext.out);
  CHECK(summary["recordings"][0]["coverage"]["trash"].get<double>() > 0.9);

  const auto learn = test::run_cli("--json learn " + pipeline + " --demos " +
                                   (dir / "rec").string() + " --out " + (dir / "model").string());
  INFO(learn.err);
  REQUIRE(learn.exit_code == 0);
  CHECK(fs::exists(dir / "model" / "bt.xml"));
}
