// PoseFeatures (see pose_features.hpp): the formulas of ilbert's feature
// kinds that need positions only.
#include "ilbert_btcpp/pose_features.hpp"

#include <algorithm>
#include <cmath>

namespace ilbert::btcpp {

PoseFeatures::PoseFeatures(std::vector<FeatureDef> defs,
                           std::function<Position(const std::string&)> position)
    : defs_(std::move(defs)), position_(std::move(position)) {
  if (!position_) throw BT::LogicError("PoseFeatures: no position function");
  auto entity = [&](const std::string& e) {
    auto it = std::find(entities_.begin(), entities_.end(), e);
    if (it != entities_.end()) return static_cast<std::size_t>(it - entities_.begin());
    entities_.push_back(e);
    return entities_.size() - 1;
  };
  for (std::size_t i = 0; i < defs_.size(); ++i) {
    const FeatureDef& d = defs_[i];
    for (std::size_t j = 0; j < i; ++j)
      if (defs_[j].name == d.name)
        throw BT::RuntimeError("PoseFeatures: feature '", d.name, "' is defined twice");
    Kind kind;
    if (d.kind == "distance")
      kind = Kind::Distance;
    else if (d.kind == "distance_xy")
      kind = Kind::DistanceXY;
    else if (d.kind == "distance_z")
      kind = Kind::DistanceZ;
    else
      throw BT::RuntimeError("PoseFeatures: feature '", d.name, "' has kind '", d.kind,
                             "' (supported: distance, distance_xy, distance_z; compute other "
                             "kinds in a FeatureSource of your own)");
    compiled_.push_back({kind, entity(d.a), entity(d.b)});
  }
  positions_.resize(entities_.size());
}

std::vector<std::string> PoseFeatures::names() const {
  std::vector<std::string> out;
  for (const auto& d : defs_) out.push_back(d.name);
  return out;
}

void PoseFeatures::request(std::vector<double>& values) {
  for (std::size_t e = 0; e < entities_.size(); ++e) positions_[e] = position_(entities_[e]);
  values.resize(compiled_.size());
  for (std::size_t i = 0; i < compiled_.size(); ++i) {
    const Position& a = positions_[compiled_[i].a];
    const Position& b = positions_[compiled_[i].b];
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    switch (compiled_[i].kind) {
      case Kind::Distance:
        values[i] = std::sqrt(dx * dx + dy * dy + dz * dz);
        break;
      case Kind::DistanceXY:
        values[i] = std::sqrt(dx * dx + dy * dy);
        break;
      case Kind::DistanceZ:
        values[i] = dz;
        break;
    }
  }
}

}  // namespace ilbert::btcpp
