#include "ilbert/scene_renderer.hpp"

#include "ilbert/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>

namespace ilbert {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Decals lie on a surface; they win a depth tie within this distance so a
// marker on a box top is never hidden by the top itself (z-fighting).
constexpr double kDecalBias = 0.002;

enum class Kind { Box, Cylinder, Bin, Decal };

struct Primitive {
  Kind kind = Kind::Box;
  std::string entity;
  Pose pose;                                         // world pose when no state names the entity
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // centre in the entity frame
  Eigen::Vector3d half = Eigen::Vector3d::Zero();    // box half extents
  double radius = 0, half_height = 0, wall = 0;
  cv::Vec3f colour{200, 200, 200};  // BGR
  bool fixture = false;
  int texture = -1;      // decal: index into the textures
  double half_side = 0;  // decal: half side of its square
};

struct Hit {
  double t = kInf;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // local frame
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();       // decal: local x, y
};

bool hit_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& half,
             Hit& h) {
  double t0 = -kInf, t1 = kInf;
  int axis = 0;
  double sign = 1;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (std::abs(o[a]) > half[a]) return false;
      continue;
    }
    double ta = (-half[a] - o[a]) / d[a], tb = (half[a] - o[a]) / d[a];
    double s = -1;
    if (ta > tb) {
      std::swap(ta, tb);
      s = 1;
    }
    if (ta > t0) {
      t0 = ta;
      axis = a;
      sign = s;
    }
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  if (t0 <= 1e-6) return false;
  h.t = t0;
  h.normal = Eigen::Vector3d::Zero();
  h.normal[axis] = sign;
  return true;
}

// Roots of |(o + t d)_xy| = r, ascending; false if the ray misses.
bool cylinder_roots(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double& ta,
                    double& tb) {
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a < 1e-14) return false;
  const double b = 2 * (o.x() * d.x() + o.y() * d.y());
  const double c = o.x() * o.x() + o.y() * o.y() - r * r;
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return false;
  const double s = std::sqrt(disc);
  ta = (-b - s) / (2 * a);
  tb = (-b + s) / (2 * a);
  return true;
}

void consider(double t, const Eigen::Vector3d& normal, Hit& h) {
  if (t > 1e-6 && t < h.t) {
    h.t = t;
    h.normal = normal;
  }
}

// A cap or floor disc/annulus at height z, radius in [r_in, r_out].
void hit_disc(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double z, double r_in,
              double r_out, double normal_z, Hit& h) {
  if (std::abs(d.z()) < 1e-12) return;
  const double t = (z - o.z()) / d.z();
  const Eigen::Vector3d p = o + t * d;
  const double rho2 = p.x() * p.x() + p.y() * p.y();
  if (rho2 <= r_out * r_out && rho2 >= r_in * r_in) consider(t, Eigen::Vector3d(0, 0, normal_z), h);
}

bool hit_cylinder(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double hh, Hit& h) {
  h.t = kInf;
  double ta, tb;
  if (cylinder_roots(o, d, r, ta, tb)) {
    const Eigen::Vector3d p = o + ta * d;
    if (std::abs(p.z()) <= hh) consider(ta, Eigen::Vector3d(p.x(), p.y(), 0).normalized(), h);
  }
  hit_disc(o, d, hh, 0, r, 1, h);
  hit_disc(o, d, -hh, 0, r, -1, h);
  return h.t < kInf;
}

// An open-topped bin: outer wall, rim, inner wall seen from inside, floor.
bool hit_bin(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double hh, double wall,
             Hit& h) {
  h.t = kInf;
  const double r_in = std::max(r - wall, 1e-4);
  double ta, tb;
  if (cylinder_roots(o, d, r, ta, tb)) {
    const Eigen::Vector3d p = o + ta * d;
    if (std::abs(p.z()) <= hh) consider(ta, Eigen::Vector3d(p.x(), p.y(), 0).normalized(), h);
  }
  hit_disc(o, d, hh, r_in, r, 1, h);
  if (cylinder_roots(o, d, r_in, ta, tb)) {
    const Eigen::Vector3d p = o + tb * d;
    if (p.z() <= hh && p.z() >= -hh + wall)
      consider(tb, -Eigen::Vector3d(p.x(), p.y(), 0).normalized(), h);
  }
  hit_disc(o, d, -hh + wall, 0, r_in, 1, h);
  hit_disc(o, d, -hh, 0, r, -1, h);
  return h.t < kInf;
}

bool hit_decal(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double half_side, Hit& h) {
  if (std::abs(d.z()) < 1e-12) return false;
  const double t = -o.z() / d.z();
  if (t <= 1e-6) return false;
  const Eigen::Vector3d p = o + t * d;
  if (std::abs(p.x()) > half_side || std::abs(p.y()) > half_side) return false;
  h.t = t;
  h.normal = Eigen::Vector3d(0, 0, d.z() < 0 ? 1 : -1);
  h.uv = p.head<2>();
  return true;
}

cv::Vec3f colour_of(const std::string& name, bool fixture) {
  // Stable, distinguishable colours from the name (the renderer knows no task).
  std::size_t hash = std::hash<std::string>{}(name);
  const float base = fixture ? 150.0f : 90.0f;
  return {base + static_cast<float>(hash % 90), base + static_cast<float>((hash / 90) % 90),
          base + static_cast<float>((hash / 8100) % 90)};
}

float sample_bilinear(const cv::Mat& img, double x, double y) {
  x = std::clamp(x, 0.0, img.cols - 1.001);
  y = std::clamp(y, 0.0, img.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const uchar* r0 = img.ptr<uchar>(y0);
  const uchar* r1 = img.ptr<uchar>(y0 + 1);
  return static_cast<float>((r0[x0] * (1 - fx) + r0[x0 + 1] * fx) * (1 - fy) +
                            (r1[x0] * (1 - fx) + r1[x0 + 1] * fx) * fy);
}

/// Gaussian noise at the cost of a table look-up: 65536 N(0, 1) samples,
/// drawn once, indexed by a xorshift generator.
class NoiseStream {
 public:
  explicit NoiseStream(std::uint64_t seed) : state_(seed ? seed : 0x9e3779b97f4a7c15ull) {}
  float next() {
    state_ ^= state_ << 13;
    state_ ^= state_ >> 7;
    state_ ^= state_ << 17;
    return table()[static_cast<std::size_t>(state_ >> 48)];
  }

 private:
  static const std::vector<float>& table() {
    static const std::vector<float> t = [] {
      std::vector<float> v(1 << 16);
      cv::RNG rng(0x6e6f697365);
      for (auto& x : v) x = static_cast<float>(rng.gaussian(1.0));
      return v;
    }();
    return t;
  }
  std::uint64_t state_;
};

}  // namespace

std::vector<EntityState> states_at(const PoseTrack& track, int frame) {
  std::vector<EntityState> states;
  const int prev = std::max(frame - 1, 0), next = std::min(frame + 1, track.frames() - 1);
  for (int e = 0; e < static_cast<int>(track.entities.size()); ++e) {
    EntityState s;
    s.name = track.entities[e];
    const Pose p = track.pose(frame, e);
    s.position = p.position;
    s.orientation = p.orientation;
    s.visible = p.valid();
    const Pose a = track.pose(prev, e), b = track.pose(next, e);
    if (next > prev && a.valid() && b.valid())
      s.velocity = (b.position - a.position) * (track.fps / (next - prev));
    states.push_back(s);
  }
  return states;
}

struct SceneRenderer::Impl {
  PinholeCamera camera;
  RenderSettings settings;
  std::vector<Primitive> primitives;
  std::vector<std::vector<cv::Mat>> textures;  // per decal: its levels, ascending
  std::vector<Eigen::Vector3d> rays;           // per pixel, unit, world frame
  std::vector<float> ray_z;                    // per pixel: camera-frame z of the unit ray
  Eigen::Vector3d light = Eigen::Vector3d(0.3, 0.2, 1.0).normalized();

  // The still layer: the primitives no state moves (fixtures, entities
  // without a state), ray cast once and reused while their poses stay, so a
  // frame only casts rays at what moves. Keyed on those primitives' poses.
  struct StillLayer {
    std::vector<double> key;
    cv::Mat3f sharp;
    cv::Mat1f zbuf;
    cv::Mat1d tbuf;
  };
  mutable std::mutex cache_mutex;  // one frame at a time: the buffers below are reused
  mutable StillLayer still;
  // Per-frame buffers, kept between frames: a 1280x720 frame allocates some
  // 60 MB, and fresh pages cost more than the ray casting.
  mutable cv::Mat3f sharp, out;
  mutable cv::Mat1f zbuf;
  mutable cv::Mat1d tbuf;
  mutable cv::Mat1i owner;

  explicit Impl(const CameraIntrinsics& in) : camera(in) {}
};

SceneRenderer::SceneRenderer(const World& world, const CameraIntrinsics& camera,
                             RenderSettings settings, std::vector<ScenePart> parts)
    : impl_(std::make_unique<Impl>(camera)) {
  Impl& m = *impl_;
  m.settings = settings;
  for (const auto& e : world.entities) {
    if (!e.shape) continue;
    const Shape& s = *e.shape;
    Primitive p;
    p.entity = e.name;
    p.pose = e.initial;
    p.offset = s.offset;
    p.colour = colour_of(e.name, e.fixture);
    p.fixture = e.fixture;
    switch (s.kind) {
      case Shape::Kind::Box:
        p.kind = Kind::Box;
        p.half = s.size / 2;
        break;
      case Shape::Kind::Cylinder:
        p.kind = s.hollow ? Kind::Bin : Kind::Cylinder;
        p.radius = s.radius;
        p.half_height = s.height / 2;
        p.wall = s.wall;
        break;
      case Shape::Kind::Sphere:
        p.kind = Kind::Cylinder;  // drawn as its bounding cylinder: good enough for a backdrop
        p.radius = s.radius;
        p.half_height = s.radius;
        break;
      case Shape::Kind::Mesh:
        continue;  // not drawn: a part on it still is
    }
    m.primitives.push_back(p);
  }
  for (auto& part : parts) {
    Primitive p;
    p.entity = part.entity;
    if (const WorldEntity* e = world.find(part.entity)) p.pose = e->initial;
    p.offset = part.offset;
    if (part.kind == ScenePart::Kind::Decal) {
      if (part.levels.empty() || part.half_side <= 0)
        throw LogicError("SceneRenderer: a decal on '" + part.entity + "' without an image");
      p.kind = Kind::Decal;
      p.texture = static_cast<int>(m.textures.size());
      p.half_side = part.half_side;
      m.textures.push_back(std::move(part.levels));
    } else {
      p.kind = Kind::Box;
      p.half = part.half;
      p.colour = part.colour;
    }
    m.primitives.push_back(p);
  }
  const int w = camera.width, h = camera.height;
  m.rays.resize(static_cast<std::size_t>(w) * h);
  m.ray_z.resize(m.rays.size());
  const Eigen::Matrix3d r_wc = m.camera.world_T_camera().linear();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector3d rc = m.camera.ray(u, v);
      m.rays[static_cast<std::size_t>(v) * w + u] = r_wc * rc;
      m.ray_z[static_cast<std::size_t>(v) * w + u] = static_cast<float>(rc.z());
    }
}

SceneRenderer::~SceneRenderer() = default;
SceneRenderer::SceneRenderer(SceneRenderer&&) noexcept = default;

const CameraIntrinsics& SceneRenderer::camera() const { return impl_->camera.intrinsics(); }

void SceneRenderer::render(const std::vector<EntityState>& states, cv::RNG& rng, cv::Mat& color,
                           cv::Mat& depth_mm) const {
  const Impl& m = *impl_;
  const int w = m.camera.width(), h = m.camera.height();
  const Eigen::Vector3d eye = m.camera.world_T_camera().translation();

  struct Placed {
    const Primitive* p;
    Eigen::Matrix3d r_t;  // local_R_world
    Eigen::Vector3d centre, eye_local, velocity;
    cv::Rect rect;
    int level = 0;
    bool still = false;  // no state moves it: drawn into the cached still layer
  };
  std::vector<Placed> placed;
  for (const auto& p : m.primitives) {
    Pose pose = p.pose;
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
    bool visible = true, named = false;
    for (const auto& s : states)
      if (s.name == p.entity) {
        pose.position = s.position;
        pose.orientation = s.orientation;
        velocity = s.velocity;
        visible = s.visible && s.position.allFinite();
        named = true;
      }
    if (!visible || !pose.position.allFinite()) continue;
    Placed q{&p, {}, {}, {}, velocity, {}, 0, false};
    q.still = (p.fixture || !named) && velocity.squaredNorm() < 1e-10;
    const Eigen::Matrix3d r = pose.orientation.normalized().toRotationMatrix();
    q.r_t = r.transpose();
    q.centre = pose.position + r * p.offset;
    q.eye_local = q.r_t * (eye - q.centre);
    Eigen::Vector3d ext = p.half;
    if (p.kind == Kind::Cylinder || p.kind == Kind::Bin) ext = {p.radius, p.radius, p.half_height};
    if (p.kind == Kind::Decal) ext = {p.half_side, p.half_side, 0};
    double u0 = kInf, v0 = kInf, u1 = -kInf, v1 = -kInf;
    bool behind = false;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner(c & 1 ? ext.x() : -ext.x(), c & 2 ? ext.y() : -ext.y(),
                                   c & 4 ? ext.z() : -ext.z());
      const Eigen::Vector3d pc = m.camera.to_camera(q.centre + r * corner);
      if (pc.z() < 0.01) {
        behind = true;
        break;
      }
      const Eigen::Vector2d px = m.camera.project_camera(pc);
      u0 = std::min(u0, px.x());
      u1 = std::max(u1, px.x());
      v0 = std::min(v0, px.y());
      v1 = std::max(v1, px.y());
    }
    cv::Rect rect(0, 0, w, h);
    if (!behind)
      rect =
          cv::Rect(
              cv::Point(static_cast<int>(std::floor(u0)) - 2, static_cast<int>(std::floor(v0)) - 2),
              cv::Point(static_cast<int>(std::ceil(u1)) + 3, static_cast<int>(std::ceil(v1)) + 3)) &
          cv::Rect(0, 0, w, h);
    if (rect.empty()) continue;
    q.rect = rect;
    if (p.kind == Kind::Decal) {
      const auto& levels = m.textures[p.texture];
      const double on_screen = std::max(u1 - u0, v1 - v0);
      q.level = static_cast<int>(levels.size()) - 1;
      for (std::size_t k = 0; k < levels.size(); ++k)
        if (levels[k].cols >= on_screen) {
          q.level = static_cast<int>(k);
          break;
        }
    }
    placed.push_back(q);
  }

  // Ray casts one placed primitive into the buffers (depth test on tbuf).
  auto draw = [&](const Placed& q, int index, cv::Mat3f& sharp, cv::Mat1f& zbuf, cv::Mat1d& tbuf,
                  cv::Mat1i* owner) {
    const Primitive& p = *q.p;
    const bool decal = p.kind == Kind::Decal;
    for (int v = q.rect.y; v < q.rect.y + q.rect.height; ++v) {
      for (int u = q.rect.x; u < q.rect.x + q.rect.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        const Eigen::Vector3d d = q.r_t * m.rays[i];
        Hit hit;
        bool ok = false;
        switch (p.kind) {
          case Kind::Box:
            ok = hit_box(q.eye_local, d, p.half, hit);
            break;
          case Kind::Cylinder:
            ok = hit_cylinder(q.eye_local, d, p.radius, p.half_height, hit);
            break;
          case Kind::Bin:
            ok = hit_bin(q.eye_local, d, p.radius, p.half_height, p.wall, hit);
            break;
          case Kind::Decal:
            ok = hit_decal(q.eye_local, d, p.half_side, hit);
            break;
        }
        if (!ok) continue;
        double& best = tbuf(v, u);
        if ((decal ? hit.t - kDecalBias : hit.t) >= best) continue;
        best = decal ? hit.t - kDecalBias : hit.t;
        zbuf(v, u) = static_cast<float>(hit.t * m.ray_z[i]);
        if (owner) (*owner)(v, u) = index;
        const Eigen::Vector3d n_world = q.r_t.transpose() * hit.normal;
        const double shade = 0.55 + 0.45 * std::max(0.0, n_world.dot(m.light));
        cv::Vec3f c = p.colour;
        if (p.fixture && m.settings.clutter_cell > 0) {
          const Eigen::Vector3d local = q.eye_local + hit.t * d;
          const auto cx = static_cast<long>(std::floor(local.x() / m.settings.clutter_cell));
          const auto cy = static_cast<long>(std::floor(local.y() / m.settings.clutter_cell));
          std::uint64_t hash = static_cast<std::uint64_t>(cx * 73856093L ^ cy * 19349663L);
          hash = (hash ^ (hash >> 13)) * 0x5bd1e995ull;
          c *= 0.6f + 0.8f * static_cast<float>((hash >> 20) % 1000) / 1000.0f;
        }
        if (decal) {
          const cv::Mat& tex = m.textures[p.texture][q.level];
          const double scale = tex.cols / (2 * p.half_side);
          // Marker frame: x right, y up; image rows go down.
          const float g = sample_bilinear(tex, (hit.uv.x() + p.half_side) * scale - 0.5,
                                          (p.half_side - hit.uv.y()) * scale - 0.5);
          c = cv::Vec3f(g, g, g);
        }
        sharp(v, u) = c * static_cast<float>(shade);
      }
    }
  };

  std::vector<double> key;
  for (const auto& q : placed)
    if (q.still) {
      key.insert(key.end(), q.centre.data(), q.centre.data() + 3);
      key.insert(key.end(), q.r_t.data(), q.r_t.data() + 9);
    }
  std::lock_guard<std::mutex> lock(m.cache_mutex);
  Impl::StillLayer& still = m.still;
  if (still.sharp.empty() || still.key != key) {
    still.sharp.create(h, w);
    still.sharp.setTo(cv::Vec3f(40, 40, 40));  // beyond the scene: a dark floor
    still.zbuf.create(h, w);
    still.zbuf.setTo(0.0f);
    still.tbuf.create(h, w);
    still.tbuf.setTo(kInf);
    for (std::size_t k = 0; k < placed.size(); ++k)
      if (placed[k].still)
        draw(placed[k], static_cast<int>(k), still.sharp, still.zbuf, still.tbuf, nullptr);
    still.key = key;
  }
  cv::Mat3f& sharp = m.sharp;
  cv::Mat1f& zbuf = m.zbuf;
  cv::Mat1d& tbuf = m.tbuf;
  cv::Mat1i& owner = m.owner;  // the moving primitive seen at each pixel (for the blur)
  still.sharp.copyTo(sharp);
  still.zbuf.copyTo(zbuf);
  still.tbuf.copyTo(tbuf);
  owner.create(h, w);
  owner.setTo(-1);
  for (std::size_t k = 0; k < placed.size(); ++k)
    if (!placed[k].still) draw(placed[k], static_cast<int>(k), sharp, zbuf, tbuf, &owner);

  cv::Mat3f& out = m.out;
  sharp.copyTo(out);
  if (m.settings.motion_blur && m.settings.exposure > 0) {
    const double e = m.settings.exposure;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const int k = owner(v, u);
        if (k < 0 || placed[k].velocity.squaredNorm() < 1e-10) continue;
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        // The streak this surface point draws while the shutter is open.
        const Eigen::Vector3d p =
            eye + (tbuf(v, u) + (placed[k].p->kind == Kind::Decal ? kDecalBias : 0.0)) * m.rays[i];
        const Eigen::Vector3d a = m.camera.to_camera(p - placed[k].velocity * (e / 2));
        const Eigen::Vector3d b = m.camera.to_camera(p + placed[k].velocity * (e / 2));
        if (a.z() <= 0.01 || b.z() <= 0.01) continue;
        const Eigen::Vector2d streak = m.camera.project_camera(b) - m.camera.project_camera(a);
        const double len = streak.norm();
        if (len < 0.5) continue;
        const int n = std::clamp(static_cast<int>(std::ceil(len)) + 1, 2,
                                 std::max(2, m.settings.max_blur_samples));
        cv::Vec3f sum(0, 0, 0);
        for (int s = 0; s < n; ++s) {
          const double f = static_cast<double>(s) / (n - 1) - 0.5;
          const int x = std::clamp(static_cast<int>(std::lround(u + f * streak.x())), 0, w - 1);
          const int y = std::clamp(static_cast<int>(std::lround(v + f * streak.y())), 0, h - 1);
          sum += sharp(y, x);
        }
        out(v, u) = sum * (1.0f / static_cast<float>(n));
      }
  }

  // Sensor noise, Gaussian: drawn from a table of N(0, 1) samples by a fast
  // generator seeded from `rng` (cv::RNG's own normals cost more than the
  // rest of the frame together).
  NoiseStream noise(rng.next() | (static_cast<std::uint64_t>(rng.next()) << 32));
  const float sd_c = static_cast<float>(m.settings.color_noise);
  color.create(h, w, CV_8UC3);
  for (int v = 0; v < h; ++v) {
    const float* src = out.ptr<float>(v);
    uchar* dst = color.ptr<uchar>(v);
    for (int i = 0; i < 3 * w; ++i)
      dst[i] = cv::saturate_cast<uchar>(sd_c > 0 ? src[i] + sd_c * noise.next() : src[i]);
  }
  const float sd_z = static_cast<float>(m.settings.depth_noise);
  depth_mm.create(h, w, CV_16UC1);
  for (int v = 0; v < h; ++v) {
    const float* z0 = zbuf.ptr<float>(v);
    auto* dr = depth_mm.ptr<std::uint16_t>(v);
    for (int u = 0; u < w; ++u) {
      if (!(z0[u] > 0)) {
        dr[u] = 0;
        continue;
      }
      const float z = sd_z > 0 ? z0[u] * (1.0f + sd_z * noise.next()) : z0[u];
      dr[u] = static_cast<std::uint16_t>(std::clamp(z * 1000.0f + 0.5f, 1.0f, 65535.0f));
    }
  }
}

}  // namespace ilbert
