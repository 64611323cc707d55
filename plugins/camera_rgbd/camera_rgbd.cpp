// camera_rgbd: records demonstrations from a camera (docs/recording.md,
// "Recording live"). Each take is one recording folder: colour frames, depth
// frames (uint16 mm, registered to colour; 0 = no return when there is no
// depth stream), meta.yaml with the camera block from the params, and the
// take's labels.csv if one is given. A take ends when the source ends, after
// max_frames, or on Ctrl-C (SIGINT), which ends the take, not the program.
#include <spdlog/spdlog.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "ilbert/demo_source.hpp"
#include "ilbert/files.hpp"
#include "ilbert/params.hpp"
#include "ilbert/recording.hpp"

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

std::string frame_name(const fs::path& dir, const char* kind, int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%06d.png", frame);
  return (dir / kind / name).string();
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
    where_ = context.where;
    base_ = context.base_dir;
    if (context.pipeline) {
      task_ = context.pipeline->task;
      entities_ = context.pipeline->entity_names();
    }
    const Settings s = settings_params().read(params, context.where);
    color_ = s.color;
    depth_ = s.depth;
    fps_ = s.fps;
    max_frames_ = s.max_frames;
    participant_ = s.participant;
    labels_ = s.labels;
    camera_ = s.camera;
    camera_.orientation.normalize();
    if (color_ == "openni2" && !depth_.empty())
      throw InputError(where_, "camera_rgbd: openni2 gives colour and depth; leave depth empty");
    if (!labels_.empty() && !fs::is_regular_file(resolve(labels_)))
      throw InputError(where_, "camera_rgbd: labels file not found: " + labels_);
  }

  std::vector<fs::path> produce(const DemoRequest& request, Progress& progress) override {
    if (request.out_dir.empty())
      throw InputError(where_, "camera_rgbd: the request has no output folder");
    std::vector<fs::path> out;
    const int takes = std::max(1, request.demos_per_participant);
    for (int k = 1; k <= takes; ++k) {
      out.push_back(
          record_take(request.out_dir / (participant_ + "_d" + std::to_string(k)), k, progress));
      spdlog::info("camera_rgbd: take {} of {} done", k, takes);
    }
    return out;
  }

 private:
  std::string resolve(const std::string& source) const {
    if (all_digits(source) || source == "openni2" || fs::path(source).is_absolute()) return source;
    return (base_ / source).string();
  }

  cv::VideoCapture open(const std::string& source, const char* what) const {
    cv::VideoCapture cap;
    if (source == "openni2") {
      cap.open(cv::CAP_OPENNI2);
      if (cap.isOpened()) cap.set(cv::CAP_PROP_OPENNI_REGISTRATION, 1);  // depth onto colour
    } else if (all_digits(source)) {
      cap.open(std::stoi(source));
    } else {
      cap.open(resolve(source));
    }
    if (!cap.isOpened())
      throw InputError(
          where_, std::string("camera_rgbd: cannot open the ") + what + " source '" + source + "'");
    return cap;
  }

  /// One take into `dir`; returns it.
  fs::path record_take(const fs::path& dir, int demo, Progress& progress) {
    cv::VideoCapture color = open(color_, "colour");
    // A printf pattern is a 16-bit PNG sequence, read with imread:
    // VideoCapture's image-sequence reader would convert it to 8 bits.
    const bool depth_files = depth_.find('%') != std::string::npos;
    cv::VideoCapture depth;
    if (!depth_.empty() && !depth_files) {
      depth = open(depth_, "depth");
      depth.set(cv::CAP_PROP_CONVERT_RGB, 0);
    }
    const bool openni = color_ == "openni2";
    fs::create_directories(dir / "color");
    fs::create_directories(dir / "depth");
    const std::vector<int> png{cv::IMWRITE_PNG_COMPRESSION, 1};
    StopOnSigint sigint;
    int frames = 0;
    cv::Mat c, d;
    while ((max_frames_ == 0 || frames < max_frames_) && !g_stop_take) {
      if (openni) {
        if (!color.grab() || !color.retrieve(c, cv::CAP_OPENNI_BGR_IMAGE) ||
            !color.retrieve(d, cv::CAP_OPENNI_DEPTH_MAP))
          break;
      } else {
        if (!color.read(c) || c.empty()) break;
        if (depth_files) {
          char name[512];
          std::snprintf(name, sizeof name, resolve(depth_).c_str(), frames);
          d = cv::imread(name, cv::IMREAD_UNCHANGED);
          if (d.empty()) break;
        } else if (!depth_.empty() && (!depth.read(d) || d.empty())) {
          break;
        }
      }
      if (c.cols != camera_.width || c.rows != camera_.height)
        throw InputError(where_, "camera_rgbd: the colour source gives " + std::to_string(c.cols) +
                                     "x" + std::to_string(c.rows) + " frames, camera says " +
                                     std::to_string(camera_.width) + "x" +
                                     std::to_string(camera_.height));
      if (d.empty()) d = cv::Mat(c.rows, c.cols, CV_16UC1, cv::Scalar(0));  // no depth: no return
      if (d.type() != CV_16UC1 || d.size() != c.size())
        throw InputError(where_,
                         "camera_rgbd: depth frames must be uint16 millimetres of the "
                         "colour frames' size (a 16-bit PNG sequence, or openni2)");
      cv::imwrite(frame_name(dir, "color", frames), c, png);
      cv::imwrite(frame_name(dir, "depth", frames), d, png);
      ++frames;
      progress.update("frames recorded", frames, max_frames_);
      d.release();
    }
    if (frames == 0)
      throw InputError(where_, "camera_rgbd: the colour source '" + color_ + "' gave no frame");
    Recording rec;
    rec.meta.task = task_;
    rec.meta.participant = participant_;
    rec.meta.demo = demo;
    rec.meta.fps = fps_;
    rec.meta.frames = frames;
    rec.meta.entities = entities_;
    rec.meta.camera = camera_;
    rec.save(dir);
    if (!labels_.empty()) {
      fs::copy_file(resolve(labels_), dir / "labels.csv", fs::copy_options::overwrite_existing);
      Recording::load(dir);  // the labels must fit this take: errors name the file and line
    }
    return dir;
  }

  SourceLocation where_;
  fs::path base_;
  std::string task_;
  std::vector<std::string> entities_;
  std::string color_, depth_, participant_, labels_;
  double fps_ = 30.0;
  int max_frames_ = 0;
  CameraIntrinsics camera_;
};

}  // namespace ilbert

ILBERT_REGISTER_PLUGIN_PARAMS(ilbert::CameraRgbd, "camera_rgbd", "1.0.0", ilbert::settings_params())
