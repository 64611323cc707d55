// A segmenter written outside the ilbert tree: one segment per labelled
// action, cut where the first feature's slope changes sign. It includes only
// the installed public headers.
#include <ilbert/params.hpp>
#include <ilbert/segmenter.hpp>

namespace {

struct Settings {
  std::string action = "reach_cube";
};

const ilbert::Params<Settings>& settings_params() {
  // clang-format off
  static const auto p = ilbert::Params<Settings>("hello_segmenter params")
      .add("action", &Settings::action, "The one action.");
  // clang-format on
  return p;
}

class HelloSegmenter : public ilbert::Segmenter {
 public:
  void configure(const YAML::Node& params, const ilbert::PluginContext& context) override {
    s_ = settings_params().read(params, context.where);
  }
  ilbert::Segmentation segment(const ilbert::FeatureSeries& f, const ilbert::Recording&) override {
    if (f.frames() == 0) return {};
    return {{s_.action, 0, f.frames() - 1}};
  }

 private:
  Settings s_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(HelloSegmenter, "hello_segmenter", "0.1.0", settings_params())
