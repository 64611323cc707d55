// A ready FeatureSource: the pipeline's condition features computed from the
// positions of its entities, as ilbert computes them from a demonstration's
// poses (distance, distance_xy, distance_z). The application hands over
// poses, not feature values.
//
//   ilbert::btcpp::PoseFeatures features(
//       {{"dis_hand_trash", "distance", "hand.wrist", "trash"},
//        {"dis_z_trash_trashcan", "distance_z", "trash", "trashcan"}},
//       [&](const std::string& entity) { return robot.position(entity); });
//
// Each definition is one line of the pipeline's `features:` (name, kind,
// of: [a, b]); a templated one (`roles:`) is one definition per binding
// (dis_hand_block, dis_hand_can, ...). The library reads no YAML: the
// application lists the features its trees use (a `clamp:` of the pipeline's
// is not applied; none of the shipped condition features has one).
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "ilbert_btcpp/nodes.hpp"

namespace ilbert::btcpp {

struct FeatureDef {
  std::string name;
  /// "distance" |a - b|, "distance_xy" |(a - b).xy|, "distance_z" (a - b).z,
  /// in metres; the positions' frame is the application's (z up for
  /// distance_xy and distance_z).
  std::string kind;
  std::string a, b;  // entity names, as in the pipeline (hand.wrist, trash)
};

using Position = std::array<double, 3>;

class PoseFeatures : public FeatureSource {
 public:
  /// `position(entity)` is asked for the current position of each entity the
  /// definitions name, once per entity per request (a NaN coordinate makes
  /// the features of that entity NaN, which fails their conditions, as an
  /// untracked entity does in ilbert). Throws BT::RuntimeError for an
  /// unknown kind (naming it and the supported ones) or a name given twice.
  PoseFeatures(std::vector<FeatureDef> defs, std::function<Position(const std::string&)> position);

  std::vector<std::string> names() const override;
  void request(std::vector<double>& values) override;

 private:
  enum class Kind { Distance, DistanceXY, DistanceZ };
  struct Compiled {
    Kind kind;
    std::size_t a, b;  // into entities_
  };
  std::vector<FeatureDef> defs_;
  std::vector<Compiled> compiled_;
  std::vector<std::string> entities_;
  std::vector<Position> positions_;
  std::function<Position(const std::string&)> position_;
};

}  // namespace ilbert::btcpp
