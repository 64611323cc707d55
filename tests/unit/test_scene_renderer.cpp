// The framework's scene renderer (ilbert/scene_renderer.hpp) and the web
// pages' picture of the scene (framework/web/scene_view.hpp): the overview
// camera frames every shipped world, states move what is drawn, parts are
// drawn only where a state puts an entity the world gives no shape, and the
// picture is labelled, cached per state and changes as things move.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ilbert/pipeline.hpp"
#include "ilbert/scene_renderer.hpp"
#include "scene_view.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

RenderSettings plain() {
  RenderSettings s;
  s.color_noise = 0;
  s.depth_noise = 0;
  s.motion_blur = false;
  s.clutter_cell = 0;
  return s;
}

World trash_world() {
  return World::load(test::source_dir() / "pipelines/worlds/tabletop_trash.yaml");
}

long differing_pixels(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::Mat grey;
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  return cv::countNonZero(grey);
}

// Every entity of the pipeline where the world starts it, the hand at
// (0.3, 0.3, 0.3).
PoseFrame start_frame(const Pipeline& pipeline, const World& world) {
  PoseFrame frame;
  frame.entities = pipeline.entity_names();
  for (const auto& name : frame.entities) {
    Pose p;
    if (const WorldEntity* e = world.find(name)) p = e->initial;
    if (name.rfind("hand", 0) == 0) p.position = {0.3, 0.3, 0.3};
    frame.poses.push_back(p);
  }
  return frame;
}

}  // namespace

TEST_CASE("the overview camera sees every entity of every shipped pipeline's world", "[scene]") {
  int worlds = 0;
  for (const auto& f : fs::directory_iterator(test::source_dir() / "pipelines")) {
    if (f.path().extension() != ".yaml") continue;
    const Pipeline p = load_pipeline(f.path(), nullptr);
    if (p.world.empty()) continue;
    const World world = World::load(p.world);
    ++worlds;
    const CameraIntrinsics in = overview_camera(world, 480, 360);
    const PinholeCamera camera(in);
    double u0 = 1e9, u1 = -1e9, v0 = 1e9, v1 = -1e9;
    for (const auto& e : world.entities) {
      if (!e.shape) continue;
      const Eigen::Vector3d half =
          e.shape->kind == Shape::Kind::Box
              ? Eigen::Vector3d(e.shape->size / 2)
              : Eigen::Vector3d(
                    e.shape->radius, e.shape->radius,
                    e.shape->kind == Shape::Kind::Sphere ? e.shape->radius : e.shape->height / 2);
      // Every corner of its shape, wherever a reset may put it.
      for (const Eigen::Vector3d& shift : {e.randomize_lo, e.randomize_hi})
        for (int c = 0; c < 8; ++c) {
          const Eigen::Vector3d corner(c & 1 ? half.x() : -half.x(), c & 2 ? half.y() : -half.y(),
                                       c & 4 ? half.z() : -half.z());
          const Eigen::Vector3d pc = camera.to_camera(
              e.initial.position + shift + e.initial.orientation * (e.shape->offset + corner));
          INFO(f.path().filename() << ": " << e.name << " corner " << c);
          REQUIRE(pc.z() > 0);
          const Eigen::Vector2d px = camera.project_camera(pc);
          CHECK(px.x() >= 0);
          CHECK(px.x() < in.width);
          CHECK(px.y() >= 0);
          CHECK(px.y() < in.height);
          u0 = std::min(u0, px.x());
          u1 = std::max(u1, px.x());
          v0 = std::min(v0, px.y());
          v1 = std::max(v1, px.y());
        }
    }
    // Framed, not lost in the distance: the table fills most of one side.
    INFO(f.path().filename());
    CHECK(std::max((u1 - u0) / in.width, (v1 - v0) / in.height) > 0.8);
  }
  CHECK(worlds >= 6);
}

TEST_CASE("the scene renderer draws shapes at their states and parts only where a state is",
          "[scene]") {
  const World world = trash_world();
  const CameraIntrinsics in = overview_camera(world, 320, 240);
  ScenePart hand;
  hand.entity = "hand.wrist";  // no shape in the world
  hand.half = {0.03, 0.03, 0.03};
  hand.colour = {0, 0, 255};
  const SceneRenderer renderer(world, in, plain(), {hand});
  cv::RNG rng(1);
  cv::Mat start, start_depth;
  renderer.render({}, rng, start, start_depth);
  REQUIRE(start.size() == cv::Size(320, 240));
  REQUIRE(start.type() == CV_8UC3);
  REQUIRE(start_depth.type() == CV_16UC1);

  // The trash's top centre: its depth is the distance along the axis.
  const WorldEntity* trash = world.find("trash");
  REQUIRE(trash);
  const PinholeCamera camera(in);
  const Eigen::Vector3d top = trash->initial.position + Eigen::Vector3d(0, 0, 0.05);
  const Eigen::Vector2d px = camera.project_camera(camera.to_camera(top));
  const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
  CHECK(std::abs(start_depth.at<std::uint16_t>(v, u) / 1000.0 - camera.to_camera(top).z()) < 0.01);

  // Moved by a state: the pixels differ where it was and where it is.
  EntityState moved;
  moved.name = "trash";
  moved.position = trash->initial.position + Eigen::Vector3d(0, -0.2, 0);
  cv::Mat after, after_depth;
  renderer.render({moved}, rng, after, after_depth);
  CHECK(differing_pixels(start, after) > 100);
  CHECK(after_depth.at<std::uint16_t>(v, u) > start_depth.at<std::uint16_t>(v, u));

  // The hand's part: not drawn without a state, drawn red where its state is.
  EntityState wrist;
  wrist.name = "hand.wrist";
  wrist.position = {0.45, 0.0, 0.2};
  cv::Mat with_hand, d;
  renderer.render({wrist}, rng, with_hand, d);
  const Eigen::Vector2d hp = camera.project_camera(camera.to_camera(wrist.position));
  const cv::Vec3b at = with_hand.at<cv::Vec3b>(static_cast<int>(hp.y()), static_cast<int>(hp.x()));
  CHECK(at[2] > 100);
  CHECK(at[0] < 20);
  CHECK(differing_pixels(start, with_hand) > 40);
}

TEST_CASE("the web picture labels the scene in people's words and changes as things move",
          "[scene][web]") {
  const Pipeline pipeline =
      load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", nullptr);
  const World world = World::load(pipeline.world);
  const web::Words words(pipeline);
  web::SceneView view(world, pipeline, words);

  // Labels: the task's objects, the hand, the mat; not the table nor the
  // bin's inner floor.
  PoseFrame frame = start_frame(pipeline, world);
  std::vector<EntityState> states;
  for (std::size_t i = 0; i < frame.entities.size(); ++i) {
    EntityState s;
    s.name = frame.entities[i];
    s.position = frame.poses[i].position;
    states.push_back(s);
  }
  std::vector<std::string> texts;
  for (const auto& l : view.labels(states)) texts.push_back(l.text);
  CHECK_THAT(texts, Catch::Matchers::VectorContains(std::string("trash")));
  CHECK_THAT(texts, Catch::Matchers::VectorContains(std::string("trashcan")));
  CHECK_THAT(texts, Catch::Matchers::VectorContains(std::string("lid")));
  CHECK_THAT(texts, Catch::Matchers::VectorContains(std::string("hand")));
  CHECK_THAT(texts, Catch::Matchers::VectorContains(std::string("drop off")));
  CHECK(std::count(texts.begin(), texts.end(), "hand") == 1);
  CHECK(std::find(texts.begin(), texts.end(), "table") == texts.end());
  CHECK(std::find(texts.begin(), texts.end(), "trashcan floor") == texts.end());

  view.update(1, frame);
  const web::SceneView::Picture first = view.picture();
  CHECK(first.tick == 1);
  const web::SceneView::Picture again = view.picture();
  CHECK(again.version == first.version);  // the same state: the cached bytes
  CHECK(again.png == first.png);
  const cv::Mat a =
      cv::imdecode(std::vector<uchar>(first.png.begin(), first.png.end()), cv::IMREAD_COLOR);
  REQUIRE(a.cols == 480);
  REQUIRE(a.rows == 360);

  // The hand moves over to the trash and lifts it.
  const int hand = pipeline.entity_index("hand.wrist");
  const int trash = pipeline.entity_index("trash");
  frame.poses[static_cast<std::size_t>(hand)].position = {0.45, 0.25, 0.2};
  frame.poses[static_cast<std::size_t>(trash)].position = {0.45, 0.25, 0.15};
  view.update(2, frame);
  const web::SceneView::Picture second = view.picture();
  CHECK(second.tick == 2);
  CHECK(second.version > first.version);
  const cv::Mat b =
      cv::imdecode(std::vector<uchar>(second.png.begin(), second.png.end()), cv::IMREAD_COLOR);
  CHECK(differing_pixels(a, b) > 200);

  // The side view: wide and low; the trash lifted shows there too.
  view.update(3, frame);
  const auto side_lifted = view.picture(web::SceneView::View::Side);
  frame.poses[static_cast<std::size_t>(trash)].position = {0.45, 0.25, 0.05};
  view.update(4, frame);
  const auto side_down = view.picture(web::SceneView::View::Side);
  const cv::Mat c = cv::imdecode(std::vector<uchar>(side_lifted.png.begin(), side_lifted.png.end()),
                                 cv::IMREAD_COLOR);
  const cv::Mat d = cv::imdecode(std::vector<uchar>(side_down.png.begin(), side_down.png.end()),
                                 cv::IMREAD_COLOR);
  REQUIRE(c.cols == 480);
  REQUIRE(c.rows == 200);
  CHECK(differing_pixels(c, d) > 100);
}

namespace {

// Pixels of the planned path's orange (BGR 0, 140, 255), and their centroid.
long orange_pixels(const web::SceneView::Picture& p, cv::Point2d* centroid = nullptr) {
  const cv::Mat m = cv::imdecode(std::vector<uchar>(p.png.begin(), p.png.end()), cv::IMREAD_COLOR);
  cv::Mat mask;
  cv::inRange(m, cv::Scalar(0, 110, 225), cv::Scalar(40, 170, 255), mask);
  if (centroid) {
    const cv::Moments mo = cv::moments(mask, true);
    *centroid = mo.m00 > 0 ? cv::Point2d(mo.m10 / mo.m00, mo.m01 / mo.m00) : cv::Point2d(-1, -1);
  }
  return cv::countNonZero(mask);
}

}  // namespace

TEST_CASE("the web picture draws the running action's planned motion where its target is",
          "[scene][web]") {
  const Pipeline pipeline =
      load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", nullptr);
  const World world = World::load(pipeline.world);
  const web::Words words(pipeline);
  web::SceneView view(world, pipeline, words);
  PoseFrame frame = start_frame(pipeline, world);
  view.update(1, frame);
  const long none = orange_pixels(view.picture());

  // A reach to the trash: from 25 cm above and behind it down to 5 cm above.
  Trajectory reach;
  reach.action = "move_to_trash";
  reach.frame = "trash";
  for (int k = 0; k <= 20; ++k) {
    Waypoint w;
    w.t = 0.1 * k;
    const double s = k / 20.0;
    w.position = Eigen::Vector3d(-0.15 * (1 - s), 0.1 * (1 - s), 0.05 + 0.2 * (1 - s));
    reach.points.push_back(w);
  }
  const long before = view.picture().version;
  view.set_motion(reach);
  const auto drawn = view.picture();
  CHECK(drawn.version > before);  // a new picture, not the cached one
  cv::Point2d at;
  const long path = orange_pixels(drawn, &at);
  CHECK(path > none + 150);
  CHECK(orange_pixels(view.picture(web::SceneView::View::Side)) > 50);

  // The trash moves 20 cm: the path moves with it, as the robot follows it.
  const int trash = pipeline.entity_index("trash");
  frame.poses[static_cast<std::size_t>(trash)].position += Eigen::Vector3d(0.0, -0.2, 0.0);
  view.update(2, frame);
  cv::Point2d moved;
  CHECK(orange_pixels(view.picture(), &moved) > none + 150);
  CHECK(cv::norm(moved - at) > 20);

  // No action running (or a primitive): no path.
  view.set_motion(Trajectory{});
  CHECK(orange_pixels(view.picture()) == none);
  // A target out of sight: no path drawn where it is not.
  view.set_motion(reach);
  frame.poses[static_cast<std::size_t>(trash)].position.setConstant(std::nan(""));
  view.update(3, frame);
  CHECK(orange_pixels(view.picture()) <= none);
}
