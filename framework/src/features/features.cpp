// PoseTrack -> FeatureSeries (paper §3.1, Table 3).
#include <algorithm>
#include <cmath>
#include <limits>

#include "ilbert/features.hpp"
#include "ilbert/geometry.hpp"

namespace ilbert {

namespace {

enum class Kind { Distance, DistanceXY, DistanceZ, Velocity, Clearance, Contact, Containment };

Kind parse_kind_or_throw(const FeatureSpec& f) {
  static const std::pair<const char*, Kind> kKinds[] = {
      {"distance", Kind::Distance},      {"distance_xy", Kind::DistanceXY},
      {"distance_z", Kind::DistanceZ},   {"velocity", Kind::Velocity},
      {"clearance", Kind::Clearance},    {"contact", Kind::Contact},
      {"containment", Kind::Containment}};
  for (const auto& [name, kind] : kKinds)
    if (f.kind == name) return kind;
  throw InputError(f.where, "feature '" + f.name + "' has unknown kind '" + f.kind + "'");
}

bool needs_shapes(Kind k) {
  return k == Kind::Clearance || k == Kind::Contact || k == Kind::Containment;
}

}  // namespace

Range feature_domain(const FeatureSpec& spec) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  Range d;
  switch (parse_kind_or_throw(spec)) {
    case Kind::Distance:
    case Kind::DistanceXY:
    case Kind::Velocity:
    case Kind::Clearance:
      d = Range{0.0, inf};
      break;
    case Kind::Contact:
    case Kind::Containment:
      d = Range{0.0, 1.0};
      break;
    case Kind::DistanceZ:
      break;
  }
  if (spec.clamp) d = Range{std::max(d.lo, spec.clamp->lo), std::min(d.hi, spec.clamp->hi)};
  return d;
}

Range feature_domain(const FeatureSpec& spec, const World* world) {
  Range d = feature_domain(spec);
  if (!world || world->workspace.isEmpty()) return d;
  const Eigen::Vector3d extent = world->workspace.sizes();
  double bound = std::numeric_limits<double>::infinity();
  switch (parse_kind_or_throw(spec)) {
    case Kind::Distance:
    case Kind::Clearance:
      bound = extent.norm();
      break;
    case Kind::DistanceXY:
      bound = extent.head<2>().norm();
      break;
    case Kind::DistanceZ:
      bound = extent.z();
      d.lo = std::max(d.lo, -bound);
      break;
    default:
      return d;
  }
  d.hi = std::min(d.hi, bound);
  return d;
}

struct FeatureComputer::Impl {
  struct Compiled {
    FeatureSpec spec;
    Kind kind;
    int a = -1, b = -1;  // entity indices in the pose order
    std::shared_ptr<const CollisionShape> shape_a, shape_b;
  };
  std::vector<Compiled> features;
};

FeatureComputer::FeatureComputer(std::vector<FeatureSpec> features,
                                 std::vector<std::string> entities, const World* world)
    : impl_(std::make_unique<Impl>()) {
  auto index_of = [&](const FeatureSpec& f, const std::string& name) {
    for (size_t i = 0; i < entities.size(); ++i)
      if (entities[i] == name) return static_cast<int>(i);
    throw InputError(f.where,
                     "feature '" + f.name + "': entity '" + name + "' is not in the poses");
  };
  auto shape_of = [&](const FeatureSpec& f, const std::string& name) {
    const WorldEntity* e = world ? world->find(name) : nullptr;
    if (!e || !e->shape)
      throw InputError(f.where, "feature '" + f.name + "' (" + f.kind +
                                    ") needs a collision shape for '" + name +
                                    "' in the world file");
    return std::make_shared<const CollisionShape>(*e->shape);
  };
  for (auto& f : features) {
    Impl::Compiled c;
    c.kind = parse_kind_or_throw(f);
    const size_t want = c.kind == Kind::Velocity ? 1 : 2;
    if (f.of.size() != want)
      throw InputError(f.where,
                       "feature '" + f.name + "' needs " + std::to_string(want) + " operand(s)");
    c.a = index_of(f, f.of[0]);
    if (want == 2) c.b = index_of(f, f.of[1]);
    if (needs_shapes(c.kind)) {
      c.shape_b = shape_of(f, f.of[1]);
      if (c.kind != Kind::Containment) c.shape_a = shape_of(f, f.of[0]);
    }
    names_.push_back(f.name);
    c.spec = std::move(f);
    impl_->features.push_back(std::move(c));
  }
}

FeatureComputer::~FeatureComputer() = default;
FeatureComputer::FeatureComputer(FeatureComputer&&) noexcept = default;
FeatureComputer& FeatureComputer::operator=(FeatureComputer&&) noexcept = default;

void FeatureComputer::compute_frame(const std::vector<Pose>& poses,
                                    const std::vector<Pose>* previous, double dt,
                                    double* out) const {
  const double nan = std::nan("");
  for (size_t k = 0; k < impl_->features.size(); ++k) {
    const auto& c = impl_->features[k];
    const Pose& pa = poses[c.a];
    double v = nan;
    if (c.kind == Kind::Velocity) {
      if (!previous || dt <= 0)
        v = pa.valid() ? 0.0 : nan;
      else if (pa.valid() && (*previous)[c.a].valid())
        v = (pa.position - (*previous)[c.a].position).norm() / dt;
    } else {
      const Pose& pb = poses[c.b];
      if (pa.valid() && pb.valid()) {
        const Eigen::Vector3d d = pa.position - pb.position;
        switch (c.kind) {
          case Kind::Distance:
            v = d.norm();
            break;
          case Kind::DistanceXY:
            v = d.head<2>().norm();
            break;
          case Kind::DistanceZ:
            v = d.z();
            break;
          case Kind::Clearance:
            v = std::max(0.0, c.shape_a->clearance(pa, *c.shape_b, pb));
            break;
          case Kind::Contact:
            v = c.shape_a->clearance(pa, *c.shape_b, pb) <= c.spec.contact_margin ? 1.0 : 0.0;
            break;
          case Kind::Containment:
            v = c.shape_b->contains(pb, pa.position) ? 1.0 : 0.0;
            break;
          case Kind::Velocity:
            break;
        }
      }
    }
    if (c.spec.clamp && !std::isnan(v)) v = std::clamp(v, c.spec.clamp->lo, c.spec.clamp->hi);
    out[k] = v;
  }
}

FeatureSeries FeatureComputer::compute(const PoseTrack& track) const {
  FeatureSeries s;
  s.fps = track.fps;
  s.names = names_;
  const int frames = track.frames();
  const int entities = static_cast<int>(track.entities.size());
  s.values.resize(frames, size());
  std::vector<Pose> cur(entities), prev(entities);
  std::vector<double> row(size());
  const double dt = track.fps > 0 ? 1.0 / track.fps : 0.0;
  for (int f = 0; f < frames; ++f) {
    for (int e = 0; e < entities; ++e) cur[e] = track.pose(f, e);
    compute_frame(cur, f > 0 ? &prev : nullptr, dt, row.data());
    for (int k = 0; k < size(); ++k) s.values(f, k) = row[k];
    std::swap(cur, prev);
  }
  for (int k = 0; k < size(); ++k) {
    const int w = impl_->features[k].spec.smooth;
    if (w > 1) {
      Eigen::MatrixXd col = s.values.col(k);
      moving_average(col, w);
      s.values.col(k) = col;
    }
  }
  return s;
}

void moving_average(Eigen::MatrixXd& values, int window) {
  if (window <= 1) return;
  const int n = static_cast<int>(values.rows());
  const int before = (window - 1) / 2, after = window - 1 - before;
  Eigen::MatrixXd out(values.rows(), values.cols());
  for (int c = 0; c < values.cols(); ++c)
    for (int i = 0; i < n; ++i) {
      double sum = 0;
      int count = 0;
      for (int j = std::max(0, i - before); j <= std::min(n - 1, i + after); ++j)
        if (!std::isnan(values(j, c))) {
          sum += values(j, c);
          ++count;
        }
      // A dropout shorter than the window is bridged by its neighbours; a longer
      // gap stays missing (NaN), never zero.
      out(i, c) = count == 0 ? std::nan("") : sum / count;
    }
  values = std::move(out);
}

std::vector<FeatureSpec> condition_feature_specs(const Pipeline& p) {
  std::vector<FeatureSpec> out;
  for (const auto& f : p.features)
    if (f.for_conditions()) out.push_back(f);
  return out;
}

std::vector<FeatureSpec> classifier_feature_specs(const Pipeline& p) {
  std::vector<FeatureSpec> out;
  for (const auto& f : p.features)
    if (f.for_classifier()) out.push_back(f);
  return out;
}

}  // namespace ilbert
