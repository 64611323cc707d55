// synthetic_rgbd: the synthetic human demonstrators (synthetic_demos) filmed
// by a simulated RGB-D camera. Each recording holds color/ and depth/ frames
// rendered by aruco_rgbd_core's pinhole renderer (the objects with their
// ArUco markers, the glove markers, image noise, depth noise, motion blur),
// a MediaPipe-style hand landmark file in camera coordinates, and, for
// evaluation only, the ground-truth poses.csv and labels.csv. An extractor
// such as aruco_rgbd then has to recover the poses from the frames.
#include <opencv2/imgcodecs.hpp>

#include "aruco_rgbd/recording_frames.hpp"
#include "aruco_rgbd/renderer.hpp"
#include "ilbert/demo_source.hpp"
#include "ilbert/files.hpp"
#include "ilbert/schema.hpp"
#include "tabletop_common/demonstrator.hpp"

namespace {

using namespace ilbert;
namespace fs = std::filesystem;

struct Settings {
  ParamNode demonstrator;  // synthetic_demos' params, checked against its declaration
  std::string dictionary = rgbd::kDefaultDictionary;
  ParamNode markers;
  // An Azure Kinect colour camera at 1280x720 above the table, looking down.
  CameraIntrinsics camera = [] {
    CameraIntrinsics c = rgbd::overhead_kinect_camera();
    c.orientation = Eigen::Quaterniond(0.0, 0.70710678, -0.70710678, 0.0);  // as always written
    return c;
  }();
  double camera_scale = 1.0;
  rgbd::RenderSettings render = [] {
    rgbd::RenderSettings r;
    r.exposure = 0.0167;  // a 60 Hz shutter, as the params have always said
    return r;
  }();
  std::string landmark_file = "hand_landmarks.csv";
  double landmark_noise = 0.003;
  std::map<std::string, std::string> landmark_names{
      {"hand.wrist", "WRIST"}, {"hand.thumb", "THUMB_TIP"}, {"hand.index", "INDEX_FINGER_TIP"}};
  int png_compression = 1;
};

const Params<Settings>& settings_params() {
  // clang-format off
  static const auto p = [] { using C = CameraIntrinsics; using R = rgbd::RenderSettings; Params<Settings> p("synthetic_rgbd params", "Synthetic demonstrations filmed by a simulated RGB-D camera: color/ and depth/ frames, a hand landmark file, ground-truth poses.csv and labels.csv (docs/recording.md)."); p.raw("demonstrator", &Settings::demonstrator, R"json({"type": "object"})json", "{}", "Params of the synthetic demonstrators (synthetic_demos' schema); their tracking noise is replaced by the camera's."); rgbd::add_marker_params(p, &Settings::dictionary, &Settings::markers); p.group("camera", "The pinhole RGB-D camera (depth aligned to colour). Defaults: an Azure Kinect colour camera at 1280x720 above the table, looking down, image right = world -y.") .add("camera.width", &Settings::camera, &C::width, "Image width, pixels.") .min(16) .add("camera.height", &Settings::camera, &C::height, "Image height, pixels.") .min(16) .add("camera.fx", &Settings::camera, &C::fx, "Focal length x, pixels.") .above(0) .add("camera.fy", &Settings::camera, &C::fy, "Focal length y, pixels.") .above(0) .add("camera.cx", &Settings::camera, &C::cx, "Principal point x, pixels.") .add("camera.cy", &Settings::camera, &C::cy, "Principal point y, pixels.") .add("camera.position", &Settings::camera, &C::position, "Camera centre in the world, metres.") .add("camera.orientation", &Settings::camera, &C::orientation, "world_R_camera as [qx, qy, qz, qw] (OpenCV camera axes: x right, y down, z forward).") .add("camera.scale", &Settings::camera_scale, "Render at this fraction of width/height (intrinsics scaled).") .above(0) .max(1) .group("render", "Sensor imperfections.") .add("render.color_noise", &Settings::render, &R::color_noise, "sd of the colour noise, grey levels.") .min(0) .add("render.depth_noise", &Settings::render, &R::depth_noise, "sd of the depth noise at 1 m, metres (linear in depth).") .min(0) .add("render.motion_blur", &Settings::render, &R::motion_blur, "Blur each surface along its image motion during the exposure.") .add("render.exposure", &Settings::render, &R::exposure, "Shutter time, seconds.") .min(0) .add("render.max_blur_samples", &Settings::render, &R::max_blur_samples, "Samples along the longest streak.") .min(2) .group("landmarks", "A MediaPipe-style hand landmark file (frame,landmark,x,y,z in camera coordinates, metres).") .add("landmarks.file", &Settings::landmark_file, "File name in each recording; empty = none.") .format("file-name") .add("landmarks.noise", &Settings::landmark_noise, "sd of each landmark coordinate, metres.") .min(0) .add("landmarks.names", &Settings::landmark_names, "Pipeline entity -> landmark name in the file.") .add("png_compression", &Settings::png_compression, "PNG compression level of the frames (0-9; 1 is fast).") .min(0) .max(9); return p; }();
  // clang-format on
  return p;
}

class SyntheticRgbd : public DemoSource {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    const Settings s = settings_params().read(params, context.where);
    where_ = context.where;
    if (!context.pipeline || context.pipeline->world.empty())
      throw InputError(where_, "synthetic_rgbd runs inside a pipeline with a world");
    world_ = World::load(context.pipeline->world);
    // The demonstrator's own params, checked against its declaration. Tracking
    // noise and dropouts are the camera's business here: they are zeroed so
    // poses.csv is the ground truth the frames are rendered from.
    const auto& demo_params = tabletop::synthetic_demos_params();
    if (auto errors = demo_params.schema().validate(*s.demonstrator, where_.file,
                                                    "stages.demos.params.demonstrator");
        !errors.empty())
      throw InputErrors(std::move(errors));
    tabletop::SyntheticDemosSettings demo = demo_params.read(*s.demonstrator, where_);
    demo.tracking.hand = 0.0;
    demo.tracking.object = 0.0;
    demo.tracking.dropout_probability = 0.0;
    demonstrator_.configure_settings(demo, context);
    entities_ = context.pipeline->entity_names();

    markers_ = rgbd::read_marker_set(s.dictionary, *s.markers, where_, &*world_);
    CameraIntrinsics in = s.camera;
    in.orientation.normalize();
    camera_ = rgbd::scaled_intrinsics(in, s.camera_scale);
    settings_ = s.render;
    png_compression_ = s.png_compression;
    landmark_file_ = s.landmark_file;
    landmark_noise_ = s.landmark_noise;
    landmark_names_ = s.landmark_names;
  }

  std::vector<fs::path> produce(const DemoRequest& request, Progress& progress) override {
    if (request.out_dir.empty())
      throw InputError(where_, "synthetic_rgbd: the request has no output folder");
    const rgbd::RgbdRenderer renderer(*world_, markers_, camera_, settings_);
    const auto plans = demonstrator_.plan_cohort(request);
    std::vector<Recording> recordings;
    long total = 0;
    for (const auto& plan : plans) {
      recordings.push_back(
          demonstrator_.record(plan, tabletop::SyntheticDemos::demo_seed(request.seed, plan)));
      total += recordings.back().meta.frames;
    }
    std::vector<fs::path> out;
    long done = 0;
    for (std::size_t k = 0; k < recordings.size(); ++k) {
      Recording& rec = recordings[k];
      const fs::path dir = request.out_dir / rec.id();
      check_write_target(dir);  // cv::imwrite below does not go through the kernel
      fs::create_directories(dir / "color");
      fs::create_directories(dir / "depth");
      rec.meta.camera = camera_;
      rec.save(dir);
      write_frames(renderer, rec, dir, tabletop::mix_seed(request.seed, k), progress, done, total);
      out.push_back(dir);
    }
    return out;
  }

 private:
  void write_frames(const rgbd::RgbdRenderer& renderer, const Recording& rec, const fs::path& dir,
                    std::uint64_t seed, Progress& progress, long& done, long total) const {
    const PoseTrack& track = *rec.poses;
    const rgbd::PinholeCamera camera(camera_);
    cv::RNG rng(seed);
    tabletop::Rng landmark_rng(tabletop::mix_seed(seed, 0x6c616e64));
    rgbd::LandmarkFrames landmarks;
    // Huffman coding only: the sensor noise leaves deflate's string matching
    // little to find, and skipping it is faster and smaller on these frames.
    const std::vector<int> png{cv::IMWRITE_PNG_COMPRESSION, png_compression_,
                               cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY};
    for (int f = 0; f < track.frames(); ++f) {
      const std::vector<rgbd::EntityState> states = rgbd::states_at(track, f);
      for (const auto& s : states)
        if (const auto n = landmark_names_.find(s.name); n != landmark_names_.end() && s.visible)
          landmarks[f][n->second] =
              camera.to_camera(s.position) + landmark_rng.normal3(landmark_noise_);
      cv::Mat color, depth;
      renderer.render(states, rng, color, depth);
      cv::imwrite(rgbd::frame_path(dir, "color", f).string(), color, png);
      cv::imwrite(rgbd::frame_path(dir, "depth", f).string(), depth, png);
      progress.update("frames", ++done, total);
    }
    if (!landmark_file_.empty()) rgbd::write_landmark_csv(dir / landmark_file_, landmarks);
  }

  SourceLocation where_;
  std::optional<World> world_;
  tabletop::SyntheticDemos demonstrator_;
  std::vector<std::string> entities_;
  rgbd::MarkerSet markers_;
  CameraIntrinsics camera_;
  rgbd::RenderSettings settings_;
  int png_compression_ = 1;
  std::string landmark_file_;
  double landmark_noise_ = 0.003;
  std::map<std::string, std::string> landmark_names_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(SyntheticRgbd, "synthetic_rgbd", "1.0.0", settings_params())
