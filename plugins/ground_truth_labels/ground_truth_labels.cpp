// Segmenter that reads the manual annotation (labels.csv) of a recording: the
// paper's "manual labels" condition (§4.3.2, Figure 7C).
#include <set>

#include "ilbert/params.hpp"
#include "ilbert/segmenter.hpp"

namespace {

struct Settings {
  std::vector<std::string> ignore{"nothing"};
};

const ilbert::Params<Settings>& settings_params() {
  // clang-format off
  static const auto p = ilbert::Params<Settings>("ground_truth_labels params")
      .add("ignore", &Settings::ignore, "Labels dropped from the segmentation, e.g. the idle class 'nothing'.");
  // clang-format on
  return p;
}

class GroundTruthLabels : public ilbert::Segmenter {
 public:
  void configure(const YAML::Node& params, const ilbert::PluginContext& context) override {
    const Settings s = settings_params().read(params, context.where);
    ignore_.insert(s.ignore.begin(), s.ignore.end());
    if (context.pipeline) {
      for (const auto& a : context.pipeline->actions) known_.insert(a.name);
    }
  }

  ilbert::Segmentation segment(const ilbert::FeatureSeries& features,
                               const ilbert::Recording& recording) override {
    const ilbert::SourceLocation where{(recording.dir / "labels.csv").string()};
    if (!recording.labels)
      throw ilbert::InputError(where,
                               "recording has no labels.csv (ground_truth_labels needs one)");
    ilbert::Segmentation out;
    for (const auto& s : *recording.labels) {
      if (ignore_.count(s.action)) continue;
      if (!known_.empty() && !known_.count(s.action))
        throw ilbert::InputError(where,
                                 "label '" + s.action + "' is not an action of the pipeline");
      if (s.last >= features.frames())
        throw ilbert::InputError(where, "segment " + s.action + " ends at frame " +
                                            std::to_string(s.last) + " but the recording has " +
                                            std::to_string(features.frames()) + " frames");
      out.push_back(s);
    }
    return out;
  }

 private:
  std::set<std::string> ignore_;
  std::set<std::string> known_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(GroundTruthLabels, "ground_truth_labels", "1.0.0", settings_params())
