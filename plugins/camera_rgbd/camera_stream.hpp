// camera_rgbd's sources and recording folders, shared by `ilbert record`
// (produce: takes one after the other, each until its source ends) and the
// live takes of the web page (start_take: until Stop).
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "ilbert/error.hpp"
#include "ilbert/recording.hpp"

namespace ilbert::camera {

/// The plugin's configuration, sources resolved against the pipeline's folder.
struct CameraConfig {
  std::string color, depth;  // as in the params (relative paths already resolved)
  std::string color_name;    // as the params say it, for messages
  CameraIntrinsics camera;
  double fps = 30.0;
  int max_frames = 0;
  std::string participant = "live";
  std::filesystem::path labels;  // empty = none
  std::string task;
  std::vector<std::string> entities;
  SourceLocation where;
  /// A camera index or openni2: a device, paced by itself, whose end is a
  /// failure (unplugged); a file or image sequence ends when it is played.
  bool device() const;
};

/// The open sources of one take. Throws InputError (one line) if a source
/// cannot be opened.
class CameraStream {
 public:
  explicit CameraStream(const CameraConfig& config);
  /// The next colour frame and its depth (uint16 mm; 0 where there is no
  /// depth stream); false when a source has no more frames. Throws
  /// InputError for a frame of another size than the camera's or a depth
  /// frame that is not uint16.
  bool read(cv::Mat& color, cv::Mat& depth);

 private:
  const CameraConfig& config_;
  cv::VideoCapture color_, depth_;
  bool openni_ = false, depth_files_ = false;
  int frame_ = 0;
};

/// Writes frame `frame` of a take into `dir` (color/, depth/); false if the
/// disk refused it.
bool write_frame(const std::filesystem::path& dir, int frame, const cv::Mat& color,
                 const cv::Mat& depth);

/// meta.yaml (and labels.csv) of a take of `frames` frames in `dir`; the
/// labels must fit the take (errors name the file and line).
void finish_recording(const CameraConfig& config, const std::filesystem::path& dir, int demo,
                      int frames);

}  // namespace ilbert::camera
