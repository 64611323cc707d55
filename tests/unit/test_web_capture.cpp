// Live capture on the Demonstrate page (docs/web.md, issue 27): with a
// camera pipeline (camera_rgbd), Start begins a take from the camera and
// Stop ends it. The camera here plays frames rendered by synthetic_rgbd (an
// image sequence played at its frame rate, as a camera sends them); the
// take goes through the server's HTTP API, is extracted, segmented and
// listed like any demonstration, and `learn` accepts the folder.
#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>
#include <chrono>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "ilbert/recording.hpp"
#include "support/test_util.hpp"
#include "support/web_rig.hpp"

namespace fs = std::filesystem;
using namespace ilbert;
using nlohmann::json;
using test::http;

namespace {

json body_of(const test::Answer& a) { return json::parse(a.body, nullptr, false); }

/// The RGB-D pipeline with `demos` as its demo source, written into `dir`.
fs::path rgbd_pipeline(const fs::path& dir, const std::string& name, const YAML::Node& demos) {
  YAML::Node p =
      YAML::LoadFile((test::source_dir() / "pipelines/trash_disposal_rgbd.yaml").string());
  p["world"] = (test::source_dir() / "pipelines/worlds/tabletop_trash.yaml").string();
  p["stages"]["demos"] = demos;
  p["demonstrations"]["per_participant"] = 1;
  YAML::Emitter out;
  out << p;
  test::write_text(dir / name, out.c_str());
  return dir / name;
}

YAML::Node camera_block(const CameraIntrinsics& c) {
  YAML::Node cam;
  cam["width"] = c.width;
  cam["height"] = c.height;
  cam["fx"] = c.fx;
  cam["fy"] = c.fy;
  cam["cx"] = c.cx;
  cam["cy"] = c.cy;
  for (int i = 0; i < 3; ++i) cam["position"].push_back(c.position[i]);
  const auto& q = c.orientation;
  for (double v : {q.x(), q.y(), q.z(), q.w()}) cam["orientation"].push_back(v);
  return cam;
}

/// The take's state as the page polls it, until `done` holds of it (60 s
/// bound a hang).
json poll_take(int port, const std::function<bool(const json&)>& done) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  json t;
  while (std::chrono::steady_clock::now() < until) {
    t = body_of(http(port, "GET", "/api/demos/take"));
    if (done(t)) return t;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return t;
}

}  // namespace

TEST_CASE(
    "serve: Start and Stop record a take from a camera, with a live preview, that learn "
    "accepts",
    "[web][camera_rgbd]") {
  test::TempDir dir("web-capture");
  // A demonstration rendered by synthetic_rgbd at 640x360.
  YAML::Node render = YAML::LoadFile(
      (test::source_dir() / "pipelines/trash_disposal_rgbd.yaml").string())["stages"]["demos"];
  render["params"]["camera"]["scale"] = 0.5;
  const fs::path render_yaml = rgbd_pipeline(dir.path(), "render.yaml", render);
  const auto made = test::run_cli("--json demos " + render_yaml.string() + " --out " +
                                  (dir / "rendered").string() + " --participants 1 --seed 3");
  INFO(made.err);
  REQUIRE(made.exit_code == 0);
  const auto rendered = find_recordings(dir / "rendered");
  REQUIRE(rendered.size() == 1);
  const Recording shown = Recording::load(rendered.front());
  REQUIRE(shown.meta.camera);
  const int frames = shown.meta.frames;
  // The person stands still for a while after the task: the camera keeps
  // sending the last frame until Stop.
  for (int f = frames; f < frames + 90; ++f)
    for (const char* kind : {"color", "depth"}) {
      char from[32], to[32];
      std::snprintf(from, sizeof from, "%06d.png", frames - 1);
      std::snprintf(to, sizeof to, "%06d.png", f);
      fs::create_hard_link(rendered.front() / kind / from, rendered.front() / kind / to);
    }

  // The camera pipeline: camera_rgbd reads those frames as its camera.
  YAML::Node camera;
  camera["plugin"] = "camera_rgbd";
  camera["params"]["color"] = (rendered.front() / "color" / "%06d.png").string();
  camera["params"]["depth"] = (rendered.front() / "depth" / "%06d.png").string();
  camera["params"]["labels"] = (rendered.front() / "labels.csv").string();
  camera["params"]["camera"] = camera_block(*shown.meta.camera);
  camera["params"]["fps"] = shown.meta.fps;
  const fs::path pipeline = rgbd_pipeline(dir.path(), "camera.yaml", camera);
  test::WebServer server(dir / "model", {}, pipeline);
  REQUIRE(server.port() > 0);
  const int port = server.port();

  CHECK(body_of(http(port, "GET", "/api/demos/take")).is_null());  // no take yet
  CHECK(http(port, "GET", "/api/demos/preview").status == 404);
  const auto t0 = std::chrono::steady_clock::now();
  auto a = http(port, "POST", "/api/demos/start", server.page_headers(), "{}");
  INFO(a.body);
  REQUIRE(a.status == 200);
  // Start answers at once (the take has just begun), not after the video.
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3));
  REQUIRE(body_of(a)["take"].is_object());
  CHECK(body_of(a)["take"]["frames"].get<int>() < frames);
  CHECK(body_of(http(port, "GET", "/api/state"))["run"]["take"].is_object());  // a reload sees it

  // While it films: the frame count grows and the preview is the camera's
  // latest frame, downscaled.
  const json early = poll_take(port, [](const json& t) { return t["frames"].get<int>() >= 10; });
  REQUIRE(early["frames"].get<int>() >= 10);
  CHECK_FALSE(early["ended"].get<bool>());
  a = http(port, "GET", "/api/demos/preview");
  REQUIRE(a.status == 200);
  CHECK_THAT(a.head, Catch::Contains("Content-Type: image/jpeg"));
  const cv::Mat preview =
      cv::imdecode(std::vector<unsigned char>(a.body.begin(), a.body.end()), cv::IMREAD_COLOR);
  REQUIRE_FALSE(preview.empty());
  CHECK(preview.cols == 480);
  CHECK(preview.rows == 270);
  // Nothing is listed (nor learned from) before Stop.
  CHECK(body_of(http(port, "GET", "/api/demos")).empty());

  // The person has shown the task: Stop.
  const json shown_all =
      poll_take(port, [&](const json& t) { return t["frames"].get<int>() >= frames; });
  REQUIRE(shown_all["frames"].get<int>() >= frames);
  a = http(port, "POST", "/api/demos/stop", server.page_headers(), "{}", true, 120000);
  INFO(a.body);
  REQUIRE(a.status == 200);
  const json demo = body_of(a);
  const int taken = demo["frames"].get<int>();
  CHECK(taken >= frames);
  CHECK(taken < frames + 90);  // ended by Stop, not by the video's end
  CHECK(demo["source"]["camera"].get<bool>());
  // Segmented like a synthesised one: the take's labels, every action of the
  // demonstration in order.
  REQUIRE(demo["segments"].size() == shown.labels->size());
  for (std::size_t i = 0; i < shown.labels->size(); ++i)
    CHECK(demo["segments"][i]["action"] == (*shown.labels)[i].action);
  CHECK(body_of(http(port, "GET", "/api/demos/take")).is_null());
  const json listed = body_of(http(port, "GET", "/api/demos"));
  REQUIRE(listed.size() == 1);
  CHECK(listed[0]["id"] == demo["id"]);
  CHECK_FALSE(listed[0].contains("error"));

  // The recording is an ordinary one: the colour frames are the camera's.
  const fs::path folder = dir / "model" / "recordings" / demo["id"].get<std::string>();
  const auto recs = find_recordings(folder);
  REQUIRE(recs.size() == 1);
  const Recording rec = Recording::load(recs.front());
  CHECK(rec.meta.frames == taken);
  CHECK(rec.has_frames);
  const cv::Mat first = cv::imread((recs.front() / "color/000000.png").string());
  const cv::Mat original = cv::imread((rendered.front() / "color/000000.png").string());
  REQUIRE(first.size() == original.size());
  CHECK(cv::norm(first, original, cv::NORM_INF) == 0);

  // Learn from the page, and `ilbert learn` on the folder.
  a = http(port, "POST", "/api/learn", server.page_headers(), "{}", true, 120000);
  INFO(a.body);
  CHECK(a.status == 200);
  const auto learn = test::run_cli("--json learn " + pipeline.string() + " --demos " +
                                   folder.string() + " --out " + (dir / "learned").string());
  INFO(learn.err);
  CHECK(learn.exit_code == 0);
  CHECK(fs::exists(dir / "learned" / "bt.xml"));
}

TEST_CASE("serve: a camera that cannot be opened or fails during a take is one line to the page",
          "[web][camera_rgbd]") {
  test::TempDir dir("web-capture-fail");
  // Tiny frames; the sixth depth frame comes as 8 bits, as from a depth
  // camera that broke.
  fs::create_directories(dir / "cam");
  fs::create_directories(dir / "depth");
  for (int f = 0; f < 40; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", f);
    cv::imwrite((dir / "cam" / name).string(), cv::Mat(48, 64, CV_8UC3, cv::Scalar(40, 80, 120)));
    cv::imwrite((dir / "depth" / name).string(),
                cv::Mat(48, 64, f == 5 ? CV_8UC1 : CV_16UC1, cv::Scalar(900)));
  }
  CameraIntrinsics cam;
  cam.width = 64;
  cam.height = 48;
  cam.fx = cam.fy = 50;
  cam.cx = 31.5;
  cam.cy = 23.5;
  YAML::Node broken;
  broken["plugin"] = "camera_rgbd";
  broken["params"]["color"] = (dir / "cam" / "%06d.png").string();
  broken["params"]["depth"] = (dir / "depth" / "%06d.png").string();
  broken["params"]["camera"] = camera_block(cam);

  SECTION("no camera: Start says so") {
    broken["params"]["color"] = (dir / "nothing" / "%06d.png").string();
    test::WebServer server(dir / "model", {}, rgbd_pipeline(dir.path(), "none.yaml", broken));
    const auto a = http(server.port(), "POST", "/api/demos/start", server.page_headers(), "{}");
    CHECK(a.status == 400);
    const std::string error = body_of(a)["error"];
    CHECK_THAT(error, Catch::Contains("cannot open the colour source"));
    CHECK(error.find('\n') == std::string::npos);
    CHECK(body_of(http(server.port(), "GET", "/api/demos/take")).is_null());
    CHECK(http(server.port(), "POST", "/api/demos/stop", server.page_headers(), "{}").status ==
          409);
  }
  SECTION("a camera that fails mid-take: the take's state says why, Stop refuses it") {
    test::WebServer server(dir / "model", {}, rgbd_pipeline(dir.path(), "broken.yaml", broken));
    const int port = server.port();
    REQUIRE(http(port, "POST", "/api/demos/start", server.page_headers(), "{}").status == 200);
    const json t = poll_take(port, [](const json& t) { return t.contains("error"); });
    REQUIRE(t.contains("error"));
    const std::string error = t["error"];
    CHECK_THAT(error, Catch::Contains("depth frames must be uint16 millimetres"));
    CHECK(error.find('\n') == std::string::npos);
    CHECK(t["frames"].get<int>() == 5);
    const auto a = http(port, "POST", "/api/demos/stop", server.page_headers(), "{}");
    CHECK(a.status == 400);
    CHECK(body_of(a)["error"] == error);
    CHECK(body_of(http(port, "GET", "/api/demos")).empty());  // nothing half-made is listed
    CHECK(fs::is_empty(dir / "model" / "recordings"));
  }
}
