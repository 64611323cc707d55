#include "camera_stream.hpp"

#include <cstdio>
#include <opencv2/imgcodecs.hpp>

namespace ilbert::camera {

namespace fs = std::filesystem;

namespace {

bool all_digits(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

std::string frame_name(const fs::path& dir, const char* kind, int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%06d.png", frame);
  return (dir / kind / name).string();
}

cv::VideoCapture open(const std::string& source, const char* what, const CameraConfig& config) {
  cv::VideoCapture cap;
  if (source == "openni2") {
    cap.open(cv::CAP_OPENNI2);
    if (cap.isOpened()) cap.set(cv::CAP_PROP_OPENNI_REGISTRATION, 1);  // depth onto colour
  } else if (all_digits(source)) {
    cap.open(std::stoi(source));
  } else if (source.find('%') != std::string::npos) {
    // A printf pattern is an image sequence: its own reader, never a probe
    // of every backend (some enumerate USB devices, and leak doing so).
    cap.open(source, cv::CAP_IMAGES);
  } else {
    cap.open(source);  // a video file, a stream URL, a GStreamer pipeline
  }
  if (!cap.isOpened())
    throw InputError(config.where, std::string("camera_rgbd: cannot open the ") + what +
                                       " source '" + source + "'");
  return cap;
}

}  // namespace

bool CameraConfig::device() const { return color == "openni2" || all_digits(color); }

CameraStream::CameraStream(const CameraConfig& config) : config_(config) {
  color_ = open(config.color, "colour", config);
  // A printf pattern is a 16-bit PNG sequence, read with imread:
  // VideoCapture's image-sequence reader would convert it to 8 bits.
  depth_files_ = config.depth.find('%') != std::string::npos;
  if (!config.depth.empty() && !depth_files_) {
    depth_ = open(config.depth, "depth", config);
    depth_.set(cv::CAP_PROP_CONVERT_RGB, 0);
  }
  openni_ = config.color == "openni2";
}

bool CameraStream::read(cv::Mat& c, cv::Mat& d) {
  d.release();
  if (openni_) {
    if (!color_.grab() || !color_.retrieve(c, cv::CAP_OPENNI_BGR_IMAGE) ||
        !color_.retrieve(d, cv::CAP_OPENNI_DEPTH_MAP))
      return false;
  } else {
    if (!color_.read(c) || c.empty()) return false;
    if (depth_files_) {
      char name[512];
      std::snprintf(name, sizeof name, config_.depth.c_str(), frame_);
      d = cv::imread(name, cv::IMREAD_UNCHANGED);
      if (d.empty()) return false;
    } else if (!config_.depth.empty() && (!depth_.read(d) || d.empty())) {
      return false;
    }
  }
  const CameraIntrinsics& cam = config_.camera;
  if (c.cols != cam.width || c.rows != cam.height)
    throw InputError(config_.where, "camera_rgbd: the colour source gives " +
                                        std::to_string(c.cols) + "x" + std::to_string(c.rows) +
                                        " frames, camera says " + std::to_string(cam.width) + "x" +
                                        std::to_string(cam.height));
  if (d.empty()) d = cv::Mat(c.rows, c.cols, CV_16UC1, cv::Scalar(0));  // no depth: no return
  if (d.type() != CV_16UC1 || d.size() != c.size())
    throw InputError(config_.where,
                     "camera_rgbd: depth frames must be uint16 millimetres of the "
                     "colour frames' size (a 16-bit PNG sequence, or openni2)");
  ++frame_;
  return true;
}

bool write_frame(const fs::path& dir, int frame, const cv::Mat& color, const cv::Mat& depth) {
  static const std::vector<int> png{cv::IMWRITE_PNG_COMPRESSION, 1};
  std::error_code ec;
  if (frame == 0) {
    fs::create_directories(dir / "color", ec);
    fs::create_directories(dir / "depth", ec);
  }
  try {
    return cv::imwrite(frame_name(dir, "color", frame), color, png) &&
           cv::imwrite(frame_name(dir, "depth", frame), depth, png);
  } catch (const cv::Exception&) {
    return false;
  }
}

void finish_recording(const CameraConfig& config, const fs::path& dir, int demo, int frames) {
  if (frames == 0)
    throw InputError(config.where,
                     "camera_rgbd: the colour source '" + config.color_name + "' gave no frame");
  Recording rec;
  rec.meta.task = config.task;
  rec.meta.participant = config.participant;
  rec.meta.demo = demo;
  rec.meta.fps = config.fps;
  rec.meta.frames = frames;
  rec.meta.entities = config.entities;
  rec.meta.camera = config.camera;
  rec.save(dir);
  if (!config.labels.empty()) {
    fs::copy_file(config.labels, dir / "labels.csv", fs::copy_options::overwrite_existing);
    Recording::load(dir);  // the labels must fit this take: errors name the file and line
  }
}

}  // namespace ilbert::camera
