// Recording folders: meta.yaml, poses.csv, labels.csv (see recording.hpp).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include <spdlog/spdlog.h>

#include "ilbert/error.hpp"
#include "ilbert/files.hpp"
#include "ilbert/recording.hpp"
#include "ilbert/schema.hpp"

namespace ilbert {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    size_t start = cell.find_first_not_of(' ');
    out.push_back(start == std::string::npos ? std::string() : cell.substr(start));
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// A pose coordinate: a number (metres, or a quaternion component) or nan /
/// empty for a missing pose. Infinities and values no tabletop reaches
/// (|v| > kMaxCoordinate) are errors, not poses a learner should fit ranges to.
constexpr double kMaxCoordinate = 1000.0;

double parse_number(const std::string& s, const SourceLocation& where, const char* column) {
  if (s == "nan" || s == "NaN" || s.empty()) return std::nan("");
  double v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size())
    throw InputError(where, std::string("column ") + column + ": '" + s + "' is not a number");
  if (!std::isnan(v) && !(std::abs(v) <= kMaxCoordinate))
    throw InputError(where, std::string("column ") + column + ": '" + s +
                                "' is outside +-1000 (metres, quaternion components)");
  return v;
}

int parse_int(const std::string& s, const SourceLocation& where, const char* column) {
  int v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size())
    throw InputError(where, std::string("column ") + column + ": '" + s + "' is not an integer");
  return v;
}

template <class T>
T get(const YAML::Node& n, const char* key, const std::string& file) {
  if (!n[key]) throw InputError(location_of(n, file), std::string("missing key '") + key + "'");
  try {
    return n[key].as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(location_of(n[key], file),
                     std::string("key '") + key + "' has the wrong type");
  }
}

std::string number(double v) {
  if (std::isnan(v)) return "nan";
  std::ostringstream ss;
  ss << std::setprecision(9) << v;
  return ss.str();
}

}  // namespace

std::string Recording::id() const { return meta.participant + "_d" + std::to_string(meta.demo); }

Recording Recording::load(const fs::path& dir) {
  Recording r;
  r.dir = dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(SourceLocation{dir.string()}, "not a recording folder");
  const fs::path meta_file = dir / "meta.yaml";
  const std::string mf = meta_file.string();
  YAML::Node meta = load_yaml_file(meta_file);
  if (!meta.IsMap()) throw InputError(SourceLocation{mf, 1, 1}, "meta.yaml must be a map");
  const int version = get<int>(meta, "ilbert_recording", mf);
  if (version != kRecordingVersion)
    throw InputError(location_of(meta["ilbert_recording"], mf),
                     "unknown recording format version " + std::to_string(version) +
                         " (this ilbert reads " + std::to_string(kRecordingVersion) + ")");
  static const std::set<std::string> kKeys = {
      "ilbert_recording", "task",     "participant", "demo",   "fps",
      "frames",           "entities", "camera",      "profile"};
  for (const auto& kv : meta)
    if (!kKeys.count(kv.first.as<std::string>()))
      throw InputError(location_of(kv.first, mf),
                       "unknown key '" + kv.first.as<std::string>() + "'");
  r.meta.task = get<std::string>(meta, "task", mf);
  r.meta.participant = get<std::string>(meta, "participant", mf);
  r.meta.demo = get<int>(meta, "demo", mf);
  r.meta.fps = get<double>(meta, "fps", mf);
  // 1e-300 fps would make a frame 1e300 s long (every velocity zero).
  if (!(r.meta.fps >= 0.1 && r.meta.fps <= 10000))
    throw InputError(location_of(meta["fps"], mf),
                     "fps " + meta["fps"].Scalar() + " is not from 0.1 to 10000 frames a second");
  r.meta.frames = get<int>(meta, "frames", mf);
  if (r.meta.frames < 0)
    throw InputError(location_of(meta["frames"], mf), "frames must not be negative");
  r.meta.entities = get<std::vector<std::string>>(meta, "entities", mf);
  if (std::set<std::string>(r.meta.entities.begin(), r.meta.entities.end()).size() !=
      r.meta.entities.size())
    throw InputError(location_of(meta["entities"], mf), "an entity is listed twice");
  // The pose track is allocated from these two: bounded before it is.
  if (static_cast<double>(r.meta.frames) * std::max<size_t>(1, r.meta.entities.size()) >
      kMaxRecordingPoses)
    throw InputError(location_of(meta["frames"], mf),
                     "frames x entities beyond " + std::to_string(kMaxRecordingPoses) +
                         " poses (8.6 h of 10 entities at 30 fps)");
  if (meta["profile"]) r.meta.profile = get<std::string>(meta, "profile", mf);
  if (const auto& c = meta["camera"]) {
    CameraIntrinsics cam;
    cam.width = get<int>(c, "width", mf);
    cam.height = get<int>(c, "height", mf);
    cam.fx = get<double>(c, "fx", mf);
    cam.fy = get<double>(c, "fy", mf);
    cam.cx = get<double>(c, "cx", mf);
    cam.cy = get<double>(c, "cy", mf);
    if (cam.width <= 0 || cam.height <= 0 || !(cam.fx > 0) || !(cam.fy > 0) ||
        !std::isfinite(cam.fx) || !std::isfinite(cam.fy))
      throw InputError(location_of(c, mf),
                       "camera width, height, fx and fy must be positive and finite");
    if (!std::isfinite(cam.cx) || !std::isfinite(cam.cy))
      throw InputError(location_of(c, mf), "camera cx and cy must be finite");
    if (c["position"]) {
      auto v = get<std::vector<double>>(c, "position", mf);
      if (v.size() != 3 ||
          !std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }))
        throw InputError(location_of(c["position"], mf), "position needs 3 finite numbers");
      cam.position = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    if (c["orientation"]) {
      auto v = get<std::vector<double>>(c, "orientation", mf);
      if (v.size() != 4 ||
          !std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }) ||
          std::abs(v[0]) + std::abs(v[1]) + std::abs(v[2]) + std::abs(v[3]) == 0)
        throw InputError(location_of(c["orientation"], mf),
                         "orientation needs qx qy qz qw, finite and not all zero");
      cam.orientation = Eigen::Quaterniond(v[3], v[0], v[1], v[2]).normalized();
    }
    r.meta.camera = cam;
  }
  r.has_frames = fs::is_directory(dir / "color", ec) && fs::is_directory(dir / "depth", ec);

  const fs::path poses_file = dir / "poses.csv";
  if (fs::exists(poses_file, ec) || fs::is_symlink(poses_file, ec)) {
    require_regular_file(poses_file);
    std::ifstream in(poses_file);
    const std::string pf = poses_file.string();
    std::string line;
    int lineno = 0;
    PoseTrack track = PoseTrack::missing(r.meta.entities, r.meta.frames, r.meta.fps);
    // Line of each (frame, entity) row: a second row for it is an error.
    std::vector<int> row_of(static_cast<size_t>(r.meta.frames) * r.meta.entities.size(), 0);
    while (std::getline(in, line)) {
      ++lineno;
      if (line.empty() || line == "\r") continue;
      auto cells = split_csv(line);
      const SourceLocation where{pf, lineno, 0};
      if (lineno == 1) {
        if (cells.empty() || cells[0] != "frame")
          throw InputError(where, "expected the header frame,entity,x,y,z,qx,qy,qz,qw");
        continue;
      }
      if (cells.size() != 9)
        throw InputError(where, "expected 9 columns (frame,entity,x,y,z,qx,qy,qz,qw), got " +
                                    std::to_string(cells.size()));
      int frame = parse_int(cells[0], where, "frame");
      if (frame < 0 || frame >= r.meta.frames)
        throw InputError(where, "frame " + cells[0] + " outside 0.." +
                                    std::to_string(r.meta.frames - 1) +
                                    " (meta.yaml frames: " + std::to_string(r.meta.frames) + ")");
      int e = track.entity_index(cells[1]);
      if (e < 0) throw InputError(where, "entity '" + cells[1] + "' is not listed in meta.yaml");
      int& first = row_of[static_cast<size_t>(frame) * r.meta.entities.size() + e];
      if (first)
        throw InputError(where, "frame " + cells[0] + " of '" + cells[1] +
                                    "' given twice (first at line " + std::to_string(first) + ")");
      first = lineno;
      Pose pose;
      pose.position =
          Eigen::Vector3d(parse_number(cells[2], where, "x"), parse_number(cells[3], where, "y"),
                          parse_number(cells[4], where, "z"));
      Eigen::Quaterniond q(parse_number(cells[8], where, "qw"), parse_number(cells[5], where, "qx"),
                           parse_number(cells[6], where, "qy"),
                           parse_number(cells[7], where, "qz"));
      // A seen entity (finite position) with qx qy qz qw all 0 has no
      // orientation at all: a writer's bug, not "unrotated".
      if (pose.position.allFinite() && q.coeffs().allFinite() && !(q.norm() > 1e-9))
        throw InputError(where,
                         "the quaternion qx qy qz qw is all zero (not a rotation; an unseen "
                         "entity's row is nan)");
      pose.orientation = q.coeffs().allFinite() && q.norm() > 1e-9 ? q.normalized()
                                                                   : Eigen::Quaterniond::Identity();
      track.set_pose(frame, e, pose);
    }
    r.poses = std::move(track);
  }

  const fs::path labels_file = dir / "labels.csv";
  if (fs::exists(labels_file, ec) || fs::is_symlink(labels_file, ec)) {
    require_regular_file(labels_file);
    std::ifstream in(labels_file);
    const std::string lf = labels_file.string();
    std::string line;
    int lineno = 0;
    Segmentation segs;
    while (std::getline(in, line)) {
      ++lineno;
      if (line.empty() || line == "\r") continue;
      auto cells = split_csv(line);
      const SourceLocation where{lf, lineno, 0};
      if (lineno == 1) {
        if (cells.empty() || cells[0] != "first")
          throw InputError(where, "expected the header first,last,action");
        continue;
      }
      // The action is the last column and may hold commas: a skill's
      // binding, place(object=cube,bin=bin_a).
      for (std::size_t k = 3; k < cells.size() && cells[2].find('(') != std::string::npos; ++k)
        cells[2] += "," + cells[k];
      if (cells.size() > 3 && cells[2].back() == ')') cells.resize(3);
      if (cells.size() != 3) throw InputError(where, "expected 3 columns (first,last,action)");
      Segment s{cells[2], parse_int(cells[0], where, "first"), parse_int(cells[1], where, "last")};
      if (s.first < 0 || s.last < s.first || s.last >= r.meta.frames)
        throw InputError(where, "segment " + cells[0] + ".." + cells[1] + " is not within 0.." +
                                    std::to_string(r.meta.frames - 1));
      if (!segs.empty() && s.first <= segs.back().last)
        throw InputError(where, "segment overlaps the previous one (starts at " + cells[0] + ")");
      if (s.action.empty()) throw InputError(where, "empty action name");
      segs.push_back(s);
    }
    r.labels = std::move(segs);
  }
  return r;
}

void Recording::save(const fs::path& out) const {
  check_write_target(out);  // before the folder is created
  std::error_code ec;
  fs::create_directories(out, ec);
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "ilbert_recording" << YAML::Value << kRecordingVersion;
  y << YAML::Key << "task" << YAML::Value << meta.task;
  y << YAML::Key << "participant" << YAML::Value << meta.participant;
  y << YAML::Key << "demo" << YAML::Value << meta.demo;
  y << YAML::Key << "fps" << YAML::Value << meta.fps;
  const int frames = poses ? poses->frames() : meta.frames;
  y << YAML::Key << "frames" << YAML::Value << frames;
  y << YAML::Key << "entities" << YAML::Value << YAML::Flow << meta.entities;
  if (!meta.profile.empty()) y << YAML::Key << "profile" << YAML::Value << meta.profile;
  if (meta.camera) {
    const auto& c = *meta.camera;
    y << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "width" << YAML::Value << c.width << YAML::Key << "height" << YAML::Value
      << c.height;
    y << YAML::Key << "fx" << YAML::Value << c.fx << YAML::Key << "fy" << YAML::Value << c.fy;
    y << YAML::Key << "cx" << YAML::Value << c.cx << YAML::Key << "cy" << YAML::Value << c.cy;
    y << YAML::Key << "position" << YAML::Value << YAML::Flow
      << std::vector<double>{c.position.x(), c.position.y(), c.position.z()};
    y << YAML::Key << "orientation" << YAML::Value << YAML::Flow
      << std::vector<double>{c.orientation.x(), c.orientation.y(), c.orientation.z(),
                             c.orientation.w()};
    y << YAML::EndMap;
  }
  y << YAML::EndMap;
  write_file_atomic(out / "meta.yaml", std::string(y.c_str()) + "\n");

  if (poses) {
    std::string csv = "frame,entity,x,y,z,qx,qy,qz,qw\n";
    csv.reserve(static_cast<size_t>(poses->frames()) * poses->entities.size() * 64);
    for (int f = 0; f < poses->frames(); ++f)
      for (int e = 0; e < static_cast<int>(poses->entities.size()); ++e) {
        const auto row = poses->data.row(f);
        csv += std::to_string(f) + "," + poses->entities[e];
        for (int k = 0; k < 7; ++k) csv += "," + number(row(7 * e + k));
        csv += "\n";
      }
    write_file_atomic(out / "poses.csv", csv);
  }
  if (labels) {
    std::string csv = "first,last,action\n";
    for (const auto& s : *labels)
      csv += std::to_string(s.first) + "," + std::to_string(s.last) + "," + s.action + "\n";
    write_file_atomic(out / "labels.csv", csv);
  }
}

std::vector<fs::path> find_recordings(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(SourceLocation{dir.string()}, "not a folder of recordings");
  if (fs::exists(dir / "meta.yaml", ec)) return {dir};
  std::vector<fs::path> out;
  std::vector<fs::path> skipped;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::error_code entry_ec;
    if (!e.is_directory(entry_ec)) {
      if (entry_ec == std::errc::too_many_symbolic_link_levels)
        throw InputError(SourceLocation{e.path().string()}, "symlink loop");
      continue;
    }
    if (fs::exists(e.path() / "meta.yaml", entry_ec))
      out.push_back(e.path());
    else
      skipped.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  std::sort(skipped.begin(), skipped.end());
  if (!out.empty())  // a folder without meta.yaml beside recordings is worth a word
    for (const auto& s : skipped)
      spdlog::warn("{}: skipped, no meta.yaml (not a recording)", s.string());
  if (out.empty())
    throw InputError(SourceLocation{dir.string()},
                     "holds no recording (no meta.yaml in it or its subfolders)");
  return out;
}

}  // namespace ilbert
