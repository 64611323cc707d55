// camera_rgbd: records demonstrations from a camera (docs/recording.md,
// "Recording live"). Each take is one recording folder: colour frames, depth
// frames (uint16 mm, registered to colour; 0 = no return when there is no
// depth stream), meta.yaml with the camera block from the params, and the
// take's labels.csv if one is given. A take of `ilbert record` ends when the
// source ends, after max_frames, or on Ctrl-C (SIGINT), which ends the take,
// not the program; a live take (the web page's Start) ends at its Stop.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>

#include "camera_stream.hpp"
#include "ilbert/demo_source.hpp"
#include "ilbert/params.hpp"
#include "live_take.hpp"

namespace ilbert {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop_take{false};
extern "C" void stop_take(int) { g_stop_take = true; }

/// SIGINT ends the take while it lives; the previous handler comes back after.
struct StopOnSigint {
  StopOnSigint() {
    g_stop_take = false;
    previous = std::signal(SIGINT, stop_take);
  }
  ~StopOnSigint() { std::signal(SIGINT, previous); }
  void (*previous)(int);
};

bool all_digits(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

struct Settings {
  std::string color, depth;
  CameraIntrinsics camera;  // every member required
  double fps = 30.0;
  int max_frames = 0;
  std::string participant = "live";
  std::string labels;
};

const Params<Settings>& settings_params() {
  using C = CameraIntrinsics;
  // clang-format off
  static const auto p = Params<Settings>("camera_rgbd params", "Demonstrations recorded from an OpenCV VideoCapture source into recording folders (docs/recording.md).")
      .add("color", &Settings::color, "Colour source: a camera index (\"0\"), a video file, an image sequence (\"frames/%06d.png\"), or \"openni2\" (an OpenNI2 depth camera: colour and registered depth). Paths relative to the pipeline file.").min_length(1).required()
      .add("depth", &Settings::depth, "Depth source beside a colour one: uint16 millimetres registered to colour: a 16-bit PNG sequence as a printf pattern (\"depth/%06d.png\", frame numbers from 0) or a VideoCapture source giving 16-bit frames; empty = no depth (frames of 0, no return).")
      .group("camera", "The colour camera: intrinsics (pixels) and pose in the world (world_T_camera, OpenCV axes), as in meta.yaml.").required()
      .add("camera.width", &Settings::camera, &C::width, "Frame width, pixels.").min(1).required()
      .add("camera.height", &Settings::camera, &C::height, "Frame height, pixels.").min(1).required()
      .add("camera.fx", &Settings::camera, &C::fx, "Focal length x, pixels.").above(0).required()
      .add("camera.fy", &Settings::camera, &C::fy, "Focal length y, pixels.").above(0).required()
      .add("camera.cx", &Settings::camera, &C::cx, "Principal point x, pixels.").required()
      .add("camera.cy", &Settings::camera, &C::cy, "Principal point y, pixels.").required()
      .add("camera.position", &Settings::camera, &C::position, "Camera centre in the world, metres.").required()
      .add("camera.orientation", &Settings::camera, &C::orientation, "Camera rotation [qx, qy, qz, qw].").required()
      .add("fps", &Settings::fps, "Frame rate written into meta.yaml.").above(0)
      .add("max_frames", &Settings::max_frames, "End a take after this many frames; 0 = when the source ends or on Ctrl-C.").min(0)
      .add("participant", &Settings::participant, "Participant name of the recordings (folders PARTICIPANT_dN).").pattern("^[A-Za-z0-9_-]+$")
      .add("labels", &Settings::labels, "A labels.csv (first,last,action) annotated for the take, copied into it (for the ground_truth_labels segmenter); empty = none.");
  // clang-format on
  return p;
}

}  // namespace

class CameraRgbd final : public DemoSource {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    base_ = context.base_dir;
    config_.where = context.where;
    if (context.pipeline) {
      config_.task = context.pipeline->task;
      config_.entities = context.pipeline->entity_names();
    }
    const Settings s = settings_params().read(params, context.where);
    config_.color_name = s.color;
    config_.color = resolve(s.color);
    config_.depth = s.depth.empty() ? s.depth : resolve(s.depth);
    config_.fps = s.fps;
    config_.max_frames = s.max_frames;
    config_.participant = s.participant;
    config_.camera = s.camera;
    config_.camera.orientation.normalize();
    if (s.color == "openni2" && !s.depth.empty())
      throw InputError(config_.where,
                       "camera_rgbd: openni2 gives colour and depth; leave depth empty");
    if (!s.labels.empty()) {
      config_.labels = resolve(s.labels);
      if (!fs::is_regular_file(config_.labels))
        throw InputError(config_.where, "camera_rgbd: labels file not found: " + s.labels);
    }
  }

  std::vector<fs::path> produce(const DemoRequest& request, Progress& progress) override {
    if (request.out_dir.empty())
      throw InputError(config_.where, "camera_rgbd: the request has no output folder");
    std::vector<fs::path> out;
    const int takes = std::max(1, request.demos_per_participant);
    for (int k = 1; k <= takes; ++k) {
      out.push_back(record_take(request.out_dir / (config_.participant + "_d" + std::to_string(k)),
                                k, progress));
      spdlog::info("camera_rgbd: take {} of {} done", k, takes);
    }
    return out;
  }

  std::unique_ptr<LiveTake> start_take(const DemoRequest& request) override {
    if (request.out_dir.empty())
      throw InputError(config_.where, "camera_rgbd: the request has no output folder");
    return camera::start_live_take(config_, request.out_dir / (config_.participant + "_d1"));
  }

 private:
  std::string resolve(const std::string& source) const {
    if (all_digits(source) || source == "openni2" || fs::path(source).is_absolute()) return source;
    return (base_ / source).string();
  }

  /// One take into `dir`, as fast as the source gives frames; returns it.
  fs::path record_take(const fs::path& dir, int demo, Progress& progress) {
    camera::CameraStream stream(config_);
    StopOnSigint sigint;
    int frames = 0;
    cv::Mat c, d;
    while ((config_.max_frames == 0 || frames < config_.max_frames) && !g_stop_take) {
      if (!stream.read(c, d)) break;
      if (!camera::write_frame(dir, frames, c, d))
        throw EnvironmentError("camera_rgbd: cannot write frame " + std::to_string(frames) +
                               " into " + dir.string());
      ++frames;
      progress.update("frames recorded", frames, config_.max_frames);
    }
    camera::finish_recording(config_, dir, demo, frames);
    return dir;
  }

  fs::path base_;
  camera::CameraConfig config_;
};

}  // namespace ilbert

ILBERT_REGISTER_PLUGIN_PARAMS(ilbert::CameraRgbd, "camera_rgbd", "1.0.0", ilbert::settings_params())
