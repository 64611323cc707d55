// Segmenter plugins cut a demonstration into action segments. The returned
// segments are ordered, non-overlapping and within [0, frames).
#pragma once

#include <filesystem>
#include <vector>

#include "ilbert/feature_series.hpp"
#include "ilbert/plugin.hpp"
#include "ilbert/recording.hpp"
#include "ilbert/segment.hpp"

namespace ilbert {

/// A training example: classifier features of one demonstration and its labels.
struct LabelledSeries {
  std::string participant;
  FeatureSeries features;
  Segmentation labels;
};

class Segmenter : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::Segmenter;

  /// `features` are the pipeline's classifier features of `recording`.
  virtual Segmentation segment(const FeatureSeries& features, const Recording& recording) = 0;

  /// Trainable segmenters override these four.
  virtual bool trainable() const { return false; }
  virtual void train(const std::vector<LabelledSeries>& examples) {
    (void)examples;
    throw LogicError("this segmenter is not trainable");
  }
  /// Throws InputError if the file is corrupt or was trained on other features.
  virtual void load(const std::filesystem::path& file) { (void)file; }
  virtual void save(const std::filesystem::path& file) const { (void)file; }
};

}  // namespace ilbert
