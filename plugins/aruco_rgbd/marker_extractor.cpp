#include "aruco_rgbd/marker_extractor.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/tracking.hpp>
#include <opencv2/tracking/tracking_legacy.hpp>

namespace ilbert::rgbd {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

cv::Ptr<cv::Tracker> make_tracker(const std::string& kind) {
  if (kind == "kcf") return cv::TrackerKCF::create();
  if (kind == "csrt") return cv::TrackerCSRT::create();
  if (kind == "mil") return cv::TrackerMIL::create();
  if (kind == "medianflow")
    return cv::legacy::upgradeTrackingAPI(cv::legacy::TrackerMedianFlow::create());
  return {};
}

// Intersection of the diagonals: the marker centre under perspective.
cv::Point2d marker_centre(const std::vector<cv::Point2f>& c) {
  const cv::Point2d p = c[0], r = cv::Point2d(c[2]) - p;
  const cv::Point2d q = c[1], s = cv::Point2d(c[3]) - q;
  const double denom = r.x * s.y - r.y * s.x;
  if (std::abs(denom) < 1e-9) return (cv::Point2d(c[0]) + cv::Point2d(c[2])) * 0.5;
  const double t = ((q.x - p.x) * s.y - (q.y - p.y) * s.x) / denom;
  return p + t * r;
}

double side_of(const std::vector<cv::Point2f>& c) {
  double s = 0;
  for (int k = 0; k < 4; ++k) s += cv::norm(c[k] - c[(k + 1) % 4]);
  return s / 4;
}

struct Detection {
  int id = -1;
  std::vector<cv::Point2f> corners;
};

}  // namespace

struct MarkerExtractor::Impl {
  struct MarkerState {
    const MarkerSpec* spec = nullptr;
    int entity = -1;
    Eigen::Matrix3d entity_rotation = Eigen::Matrix3d::Identity();  // world_R_entity, last known
    Eigen::Matrix3d world_rotation = Eigen::Matrix3d::Identity();   // the world file's
    bool fixture = false;        // a world fixture never turns: its orientation is the world's
    bool seen_prev = false;      // found, by detection or tracker, in the previous frame
    bool detected_prev = false;  // detected in the previous frame (tracker not yet initialised)
    cv::Rect2d box;
    cv::Point2d centre, shift;
    double side_px = 0;
    double depth = kNaN;  // camera z of the last position, metres
    cv::Ptr<cv::Tracker> tracker;
    bool tracking = false;
    int tracked_frames = 0;
  };

  std::vector<std::string> entities;
  MarkerSet markers;
  PinholeCamera camera;
  ExtractorSettings settings;
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  std::vector<MarkerState> states;
  std::vector<Eigen::Quaterniond> fixed_orientations;  // per entity: the world's, else identity
  cv::Mat prev_color;
  long frame = 0;
  long last_full_search = -1000000;
  long full_searches = 0;

  Impl(std::vector<std::string> e, MarkerSet m, const CameraIntrinsics& c, ExtractorSettings s)
      : entities(std::move(e)), markers(std::move(m)), camera(c), settings(std::move(s)) {}

  void detect_in(const cv::Mat& gray, cv::Rect roi, double scale, std::vector<Detection>& out) {
    roi &= cv::Rect(0, 0, gray.cols, gray.rows);
    if (roi.width < 8 || roi.height < 8) return;
    cv::Mat sub = gray(roi);
    if (scale < 0.999) cv::resize(sub, sub, cv::Size(), scale, scale, cv::INTER_AREA);
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(sub, markers.dictionary, corners, ids, params);
    for (std::size_t k = 0; k < ids.size(); ++k) {
      Detection d{ids[k], corners[k]};
      for (auto& p : d.corners)
        p = cv::Point2f(static_cast<float>((p.x + 0.5) / scale - 0.5 + roi.x),
                        static_cast<float>((p.y + 0.5) / scale - 0.5 + roi.y));
      // Corners at full resolution: the window spans about half a cell.
      const double cell = side_of(d.corners) / (markers.dictionary->markerSize + 2);
      const int win = std::clamp(static_cast<int>(cell / 2), 2, 6);
      cv::cornerSubPix(gray, d.corners, cv::Size(win, win), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.01));
      out.push_back(std::move(d));
    }
  }

  double depth_at(const cv::Mat& depth_mm, cv::Point2d at) const {
    if (depth_mm.empty()) return kNaN;
    const int r = std::max(settings.depth_window / 2, 0);
    const int u = static_cast<int>(std::lround(at.x)), v = static_cast<int>(std::lround(at.y));
    float values[256];
    int n = 0;
    for (int y = std::max(v - r, 0); y <= std::min(v + r, depth_mm.rows - 1); ++y)
      for (int x = std::max(u - r, 0); x <= std::min(u + r, depth_mm.cols - 1) && n < 256; ++x)
        if (const auto d = depth_mm.at<std::uint16_t>(y, x); d > 0) values[n++] = d;
    if (n == 0) return kNaN;
    std::nth_element(values, values + n / 2, values + n);
    return values[n / 2] / 1000.0;
  }

  // The median depth within `radius` px of `at` among the pixels within
  // `tolerance` of `expected`: a tracker box a few pixels off the marker still
  // reads the marker's surface, not the table beside it.
  double depth_near(const cv::Mat& depth_mm, cv::Point2d at, int radius, double expected,
                    double tolerance) const {
    if (depth_mm.empty() || !std::isfinite(expected)) return kNaN;
    const int u = static_cast<int>(std::lround(at.x)), v = static_cast<int>(std::lround(at.y));
    const int step = std::max(1, radius / 6);
    std::vector<float> values;
    for (int y = std::max(v - radius, 0); y <= std::min(v + radius, depth_mm.rows - 1); y += step)
      for (int x = std::max(u - radius, 0); x <= std::min(u + radius, depth_mm.cols - 1); x += step)
        if (const auto d = depth_mm.at<std::uint16_t>(y, x);
            d > 0 && std::abs(d / 1000.0 - expected) <= tolerance)
          values.push_back(d);
    if (values.empty()) return kNaN;
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    return values[values.size() / 2] / 1000.0;
  }

  /// The marker's pose from its corners: camera-frame centre and world_R_entity
  /// (a marker lies in its entity's x-y plane facing +z, docs/recording.md).
  /// IPPE gives two planar solutions; nearly face-on they fit the corners
  /// alike, so the one nearest the last orientation wins unless it fits
  /// clearly worse.
  /// The entity's orientation to use comes back in `rotation` (unchanged for
  /// a fixture or without measure_orientation); NaN centre: no solution.
  Eigen::Vector3d marker_pose(const MarkerState& s, const std::vector<cv::Point2f>& corners,
                              Eigen::Matrix3d& rotation) const {
    const float h = static_cast<float>(s.spec->size / 2);
    const std::vector<cv::Point3f> square{{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
    std::vector<cv::Mat> rvecs, tvecs;
    cv::Mat_<double> errors;  // fixed type: OpenCV would pick float for float points
    const int n =
        cv::solvePnPGeneric(square, corners, camera.matrix(), cv::noArray(), rvecs, tvecs, false,
                            cv::SOLVEPNP_IPPE_SQUARE, cv::noArray(), cv::noArray(), errors);
    rotation = s.entity_rotation;
    if (n <= 0) return Eigen::Vector3d::Constant(kNaN);
    const Eigen::Matrix3d world_r_camera = camera.world_T_camera().linear();
    int best = 0;
    double best_angle = kNaN;
    const double least = errors(0);
    for (int k = 0; k < n; ++k) {
      if (errors(k) > 2 * least + 0.5) continue;
      cv::Mat r;
      cv::Rodrigues(rvecs[k], r);
      Eigen::Matrix3d camera_r_marker;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) camera_r_marker(i, j) = r.at<double>(i, j);
      const Eigen::Matrix3d world_r = world_r_camera * camera_r_marker;
      const double angle = Eigen::AngleAxisd(s.entity_rotation.transpose() * world_r).angle();
      if (!(angle >= best_angle)) {
        best_angle = angle;
        best = k;
        if (settings.measure_orientation && !s.fixture) rotation = world_r;
      }
    }
    const cv::Mat& t = tvecs[static_cast<std::size_t>(best)];
    return {t.at<double>(0), t.at<double>(1), t.at<double>(2)};
  }

  Eigen::Vector3d entity_position(const MarkerState& s,
                                  const Eigen::Vector3d& marker_camera) const {
    const Eigen::Matrix3d& r = settings.turn_offset ? s.entity_rotation : s.world_rotation;
    return camera.to_world(marker_camera) - r * s.spec->offset;
  }

  FrameResult run(const cv::Mat& color, const cv::Mat& depth_mm) {
    FrameResult result;
    result.positions.assign(entities.size(), Eigen::Vector3d::Constant(kNaN));
    result.orientations = fixed_orientations;
    result.sources.assign(entities.size(), Source::Missing);
    cv::Mat gray;
    if (color.channels() == 3)
      cv::cvtColor(color, gray, cv::COLOR_BGR2GRAY);
    else
      gray = color;

    std::vector<Detection> found;
    std::vector<char> have(states.size(), 0);
    auto collect = [&](std::vector<Detection>& dets) {
      for (auto& d : dets) {
        int k = -1;
        for (std::size_t i = 0; i < states.size(); ++i)
          if (states[i].spec->id == d.id) k = static_cast<int>(i);
        if (k < 0) {
          if (std::find(result.unknown_ids.begin(), result.unknown_ids.end(), d.id) ==
              result.unknown_ids.end())
            result.unknown_ids.push_back(d.id);
          continue;
        }
        if (have[k]) continue;
        have[k] = 1;
        found.push_back(std::move(d));
      }
      dets.clear();
    };

    std::vector<Detection> dets;
    if (settings.roi_search && frame > 0) {
      // Regions around where each marker was, grown by its motion; overlapping
      // regions merged so a marker is never cut in two.
      std::vector<cv::Rect> rois;
      std::vector<double> scales;
      for (const auto& s : states) {
        if (!s.seen_prev) continue;
        const cv::Point2d c = s.centre + s.shift;
        const double half = s.side_px * (0.5 + settings.roi_margin) + cv::norm(s.shift);
        cv::Rect r(cv::Point(static_cast<int>(c.x - half), static_cast<int>(c.y - half)),
                   cv::Point(static_cast<int>(c.x + half) + 1, static_cast<int>(c.y + half) + 1));
        rois.push_back(r);
        scales.push_back(std::min(1.0, settings.roi_marker_px / std::max(s.side_px, 1.0)));
      }
      for (bool merged = true; merged;) {
        merged = false;
        for (std::size_t i = 0; i < rois.size() && !merged; ++i)
          for (std::size_t j = i + 1; j < rois.size() && !merged; ++j)
            if ((rois[i] & rois[j]).area() > 0) {
              rois[i] |= rois[j];
              scales[i] = std::max(scales[i], scales[j]);
              rois.erase(rois.begin() + static_cast<long>(j));
              scales.erase(scales.begin() + static_cast<long>(j));
              merged = true;
            }
      }
      for (std::size_t i = 0; i < rois.size(); ++i) detect_in(gray, rois[i], scales[i], dets);
      collect(dets);
    }
    const bool all = std::all_of(have.begin(), have.end(), [](char h) { return h != 0; });
    if (!settings.roi_search ||
        (!all && frame - last_full_search >= settings.full_search_interval)) {
      // The first search and every tenth are at full resolution: a small
      // marker that appears is not missed for good at the reduced one.
      const double scale =
          (!settings.roi_search || full_searches % 10 == 0) ? 1.0 : settings.search_scale;
      detect_in(gray, cv::Rect(0, 0, gray.cols, gray.rows), scale, dets);
      collect(dets);
      last_full_search = frame;
      ++full_searches;
    }

    for (std::size_t k = 0; k < states.size(); ++k) {
      MarkerState& s = states[k];
      const Detection* d = nullptr;
      for (const auto& f : found)
        if (f.id == s.spec->id) d = &f;
      Eigen::Vector3d pnp = Eigen::Vector3d::Constant(kNaN);
      Eigen::Matrix3d rotation;
      if (d) {
        pnp = marker_pose(s, d->corners, rotation);
        if (!pnp.allFinite()) d = nullptr;  // degenerate corners: as if not detected
      }
      if (d) {
        const cv::Point2d c = marker_centre(d->corners);
        s.entity_rotation = rotation;
        Eigen::Vector3d point = pnp;
        if (settings.depth_correction) {
          const double z = depth_at(depth_mm, c);
          // The depth at the centre is the marker's surface unless something
          // in front of it (or a hole) disagrees with PnP: then keep PnP.
          if (std::isfinite(z) && std::abs(z - pnp.z()) <= settings.depth_tolerance)
            point = camera.back_project(c.x, c.y, z);
        }
        s.shift = s.seen_prev ? c - s.centre : cv::Point2d(0, 0);
        s.centre = c;
        s.box = cv::boundingRect(d->corners);
        s.side_px = side_of(d->corners);
        s.depth = point.z();
        s.seen_prev = s.detected_prev = true;
        s.tracking = false;
        s.tracked_frames = 0;
        result.positions[s.entity] = entity_position(s, point);
        result.orientations[s.entity] = Eigen::Quaterniond(s.entity_rotation);
        result.sources[s.entity] = Source::Marker;
        continue;
      }
      s.detected_prev = s.detected_prev && s.seen_prev;
      if (!s.tracker.empty() && s.seen_prev && s.tracked_frames < settings.tracker_max_frames &&
          (s.tracking || s.detected_prev)) {
        bool ok = true;
        if (!s.tracking) {
          // Re-initialised on the last frame the marker was detected in.
          s.tracker = make_tracker(settings.tracker);
          const cv::Rect init = cv::Rect(s.box) & cv::Rect(0, 0, color.cols, color.rows);
          ok = init.area() > 0;
          if (ok) s.tracker->init(prev_color, init);
          s.tracking = ok;
        }
        cv::Rect box;
        ok = ok && s.tracker->update(color, box);
        const cv::Point2d c(box.x + box.width / 2.0, box.y + box.height / 2.0);
        ok = ok && c.x >= 0 && c.y >= 0 && c.x < color.cols && c.y < color.rows;
        // Only depth near the last one counts: a tracker that drifted onto
        // something else finds none and the entity is missing.
        const int radius = std::max(settings.depth_window / 2,
                                    static_cast<int>(std::min(box.width, box.height) / 4));
        const double z =
            ok ? depth_near(depth_mm, c, radius, s.depth, settings.depth_tolerance) : kNaN;
        ok = ok && std::isfinite(z);
        if (ok) {
          s.shift = c - s.centre;
          s.centre = c;
          s.box = box;
          s.depth = z;
          s.detected_prev = false;
          ++s.tracked_frames;
          result.positions[s.entity] = entity_position(s, camera.back_project(c.x, c.y, z));
          result.orientations[s.entity] = Eigen::Quaterniond(s.entity_rotation);
          result.sources[s.entity] = Source::Tracker;
          continue;
        }
      }
      s.seen_prev = s.detected_prev = s.tracking = false;
    }
    prev_color = color.clone();
    ++frame;
    return result;
  }
};

MarkerExtractor::MarkerExtractor(std::vector<std::string> entities, MarkerSet markers,
                                 const CameraIntrinsics& camera, ExtractorSettings settings,
                                 const World* world)
    : impl_(std::make_unique<Impl>(std::move(entities), std::move(markers), camera,
                                   std::move(settings))) {
  Impl& m = *impl_;
  m.fixed_orientations.assign(m.entities.size(), Eigen::Quaterniond::Identity());
  for (std::size_t e = 0; e < m.entities.size() && world; ++e)
    if (const WorldEntity* w = world->find(m.entities[e]))
      m.fixed_orientations[e] = w->initial.orientation.normalized();
  for (const auto& spec : m.markers.markers) {
    const auto it = std::find(m.entities.begin(), m.entities.end(), spec.entity);
    if (it == m.entities.end()) continue;  // a marker of an entity the pipeline does not track
    Impl::MarkerState s;
    s.spec = &spec;
    s.entity = static_cast<int>(it - m.entities.begin());
    if (world)
      if (const WorldEntity* e = world->find(spec.entity)) {
        s.entity_rotation = e->initial.orientation.normalized().toRotationMatrix();
        s.world_rotation = s.entity_rotation;
        s.fixture = e->fixture;
      }
    s.tracker = make_tracker(m.settings.tracker);
    m.states.push_back(s);
  }
}

MarkerExtractor::~MarkerExtractor() = default;

FrameResult MarkerExtractor::process(const cv::Mat& color, const cv::Mat& depth_mm) {
  return impl_->run(color, depth_mm);
}

FrameResult MarkerExtractor::skip() {
  Impl& m = *impl_;
  for (auto& s : m.states) s.seen_prev = s.detected_prev = s.tracking = false;
  m.prev_color.release();
  ++m.frame;
  FrameResult r;
  r.positions.assign(m.entities.size(), Eigen::Vector3d::Constant(kNaN));
  r.orientations = m.fixed_orientations;
  r.sources.assign(m.entities.size(), Source::Missing);
  return r;
}

const std::vector<std::string>& MarkerExtractor::entities() const { return impl_->entities; }

void smooth_positions(PoseTrack& track, int window) {
  if (window <= 1) return;
  const int before = (window - 1) / 2, after = window - 1 - before;
  const Eigen::MatrixXd in = track.data;
  for (int e = 0; e < static_cast<int>(track.entities.size()); ++e)
    for (int f = 0; f < track.frames(); ++f) {
      if (!in.block(f, 7 * e, 1, 3).allFinite()) continue;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int n = 0;
      for (int g = std::max(0, f - before); g <= std::min(track.frames() - 1, f + after); ++g) {
        const Eigen::Vector3d p = in.block(g, 7 * e, 1, 3).transpose();
        if (!p.allFinite()) continue;
        sum += p;
        ++n;
      }
      track.data.block(f, 7 * e, 1, 3) = (sum / n).transpose();
    }
}

int detect_markers_bare(const cv::Mat& color, const cv::Ptr<cv::aruco::Dictionary>& dictionary) {
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(color, dictionary, corners, ids);
  return static_cast<int>(ids.size());
}

}  // namespace ilbert::rgbd
