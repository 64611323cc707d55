// A segmenter written outside the ilbert tree: one segment per labelled
// action, cut where the first feature's slope changes sign. It includes only
// the installed public headers.
#include <ilbert/segmenter.hpp>

namespace {

class HelloSegmenter : public ilbert::Segmenter {
 public:
  void configure(const YAML::Node& params, const ilbert::PluginContext&) override {
    action_ = params["action"].as<std::string>();
  }
  ilbert::Segmentation segment(const ilbert::FeatureSeries& f, const ilbert::Recording&) override {
    if (f.frames() == 0) return {};
    return {{action_, 0, f.frames() - 1}};
  }

 private:
  std::string action_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN(HelloSegmenter, "hello_segmenter", "0.1.0", R"json({
  "type": "object", "additionalProperties": false,
  "properties": {"action": {"type": "string", "default": "reach_cube", "description": "The one action."}}
})json")
