// Entity positions from RGB-D frames (paper §3.1): ArUco markers, each
// marker's centre lifted to 3D with the aligned depth (the PnP estimate when
// depth has no return there), a model-free OpenCV tracker that predicts a
// marker's image position while detection fails (motion blur), re-initialised
// at every detection, and a moving average. A gap no tracker bridges stays
// missing (NaN), never zero.
//
// Speed: a marker seen in the previous frame is searched for only in a region
// around where it was (grown by its motion), at a resolution that keeps it
// about `roi_marker_px` wide, corners refined at full resolution; the whole
// frame is searched (at `search_scale`) only while a marker is lost.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "aruco_rgbd/markers.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/world.hpp"

namespace ilbert::rgbd {

struct ExtractorSettings {
  std::string tracker = "medianflow";  // medianflow | kcf | csrt | mil | none
  int tracker_max_frames = 60;         // longest run of frames a tracker alone may bridge
  bool depth_correction = true;
  int depth_window = 5;  // px: median of valid depth in this square at the centre
  double depth_tolerance =
      0.05;  // metres: depth further than this from the PnP estimate is rejected
  bool roi_search = true;
  double roi_margin = 1.0;       // region = marker box grown by this many marker sizes per side
  double roi_marker_px = 48;     // detect in a region downscaled so the marker is about this wide
  double search_scale = 0.5;     // resolution of the whole-frame search
  int full_search_interval = 1;  // while a marker is lost: whole-frame search every N frames
  // Entity orientation from the marker's pose (IPPE on its four corners; of
  // the two planar solutions the one nearest the last orientation). false:
  // the world file's fixed orientation. Fixtures always keep the world's.
  bool measure_orientation = true;
  // Turn the marker offset by the measured orientation (objects that turn).
  // Off by default: a small or blurred marker's tilt noise (p95 15 degrees
  // on the rendered carry) times its offset costs more position accuracy
  // than the world's fixed orientation does on the upright tabletop objects.
  bool turn_offset = false;
};

/// How one entity's position was obtained in a frame.
enum class Source : unsigned char { Missing, Marker, Tracker, Landmarks };

struct FrameResult {
  std::vector<Eigen::Vector3d> positions;  // per entity, world frame; NaN = missing
  /// Per entity, world frame: measured at a detection, the last measured one
  /// while the tracker bridges, the world's (or identity) otherwise.
  std::vector<Eigen::Quaterniond> orientations;
  std::vector<Source> sources;
  std::vector<int> unknown_ids;  // detected ids no entity has
};

class MarkerExtractor {
 public:
  /// `entities` in output order; entities without a marker stay missing here
  /// (landmark files fill them). `world` (may be null) gives each entity's
  /// fixed orientation for the marker offset.
  MarkerExtractor(std::vector<std::string> entities, MarkerSet markers,
                  const CameraIntrinsics& camera, ExtractorSettings settings, const World* world);
  ~MarkerExtractor();

  /// One frame: BGR colour and uint16 depth in millimetres (may be empty:
  /// no depth correction). Frames must come in order; call skip() for a
  /// frame that could not be read.
  FrameResult process(const cv::Mat& color, const cv::Mat& depth_mm);
  /// A frame with no usable image: every entity missing, trackers dropped.
  FrameResult skip();

  const std::vector<std::string>& entities() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Centred moving average over `window` frames of every position column
/// (missing frames ignored; a missing frame stays missing).
void smooth_positions(PoseTrack& track, int window);

/// OpenCV's bare detection (default parameters, whole frame): the benchmark's
/// reference. Returns the number of markers found.
int detect_markers_bare(const cv::Mat& color, const cv::Ptr<cv::aruco::Dictionary>& dictionary);

}  // namespace ilbert::rgbd
