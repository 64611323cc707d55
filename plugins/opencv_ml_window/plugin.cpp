// opencv_ml_window as a segmenter plugin: params -> SegmenterConfig, the
// pipeline's actions as classes, the model file next to the pipeline.
#include <set>

#include "ilbert/params.hpp"
#include "ilbert/segmenter.hpp"
#include "opencv_ml_window/window_segmenter.hpp"

namespace {

using namespace ilbert;
using namespace ilbert::segmentation;

struct Settings {
  SegmenterConfig config;  // but its model and window:
  ModelParams model;
  WindowSpec window;
  std::string model_file;
};

// Every kind of classifiers.hpp, by its name there.
std::vector<std::pair<std::string, ModelKind>> model_kinds() {
  std::vector<std::pair<std::string, ModelKind>> out;
  for (const auto& name : model_kind_names()) out.emplace_back(name, *parse_model_kind(name));
  return out;
}

const Params<Settings>& settings_params() {
  using M = ModelParams;
  using C = SegmenterConfig;
  // clang-format off
  static const auto p = Params<Settings>("opencv_ml_window params", "Action segmentation by an OpenCV ml classifier over a rolling window of classifier features (paper §3.1, §4.3.1), decoded into an action sequence by Viterbi over the action orders seen in training (docs/segmentation.md).")
      .choice("classifier", &Settings::model, &M::kind, model_kinds(), "Model of Table 1: logistic_regression, perceptron (ANN_MLP without hidden layer), linear_svm, svm_poly3 (polynomial kernel of degree 3), knn, decision_tree, random_forest, mlp. A loaded model_file decides this itself.")
      .add("model_file", &Settings::model_file, "Trained model (from `ilbert train-segmenter`), relative to the pipeline file; empty = untrained (train it first).").format("path")
      .add("window_before", &Settings::window, &WindowSpec::before, "Frames before each frame in its window (paper: 5).").min(0)
      .add("window_after", &Settings::window, &WindowSpec::after, "Frames after each frame in its window (paper: 5).").min(0)
      .add("samples_per_class", &Settings::config, &C::samples_per_class, "Class balancing (§3.1): frames of every class in the training set, drawn without replacement from larger classes and repeated from smaller ones.").min(1)
      .add("idle_class", &Settings::config, &C::idle_class, "Class of the frames outside every labelled action (the paper's 'Nothing'); never output as a segment.")
      .choice("decoder", &Settings::config, &C::decoder, {{"viterbi", Decoder::Viterbi}, {"argmax", Decoder::Argmax}}, "viterbi: most likely action sequence under the orders and lengths seen in training; argmax: the per-frame decision (the paper's).")
      .add("min_segment_frames", &Settings::config, &C::min_segment_frames, "viterbi: shortest segment, frames; 0 = half the shortest training segment.").min(0)
      .add("transition_smoothing", &Settings::config, &C::transition_smoothing, "viterbi: pseudo-count of every action order, so an order never seen in training stays possible.").above(0)
      .add("svm_c", &Settings::model, &M::svm_c, "SVMs: the C of C-SVC.").above(0)
      .add("svm_gamma", &Settings::model, &M::svm_gamma, "svm_poly3: kernel gamma; 0 = 1 / input dimension.").min(0)
      .add("svm_coef0", &Settings::model, &M::svm_coef0, "svm_poly3: kernel coef0, (gamma <u,v> + coef0)^3.")
      .add("knn_k", &Settings::model, &M::knn_k, "knn: neighbours.").min(1)
      .add("forest_trees", &Settings::model, &M::forest_trees, "random_forest: trees.").min(1)
      .add("tree_max_depth", &Settings::model, &M::tree_max_depth, "decision_tree, random_forest: depth limit; 0 = unlimited (forest: 64).").min(0)
      .add("mlp_hidden", &Settings::model, &M::mlp_hidden, "mlp: hidden layer sizes.").items_min(1).min_items(1)
      .add("max_iterations", &Settings::model, &M::max_iterations, "logistic_regression, perceptron, mlp: training iterations.").min(1)
      .add("seed", &Settings::model, &M::seed, "Seed of the balancing draw and the models' initialisation.").min(0);
  // clang-format on
  return p;
}

class OpencvMlWindow : public Segmenter {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    where_ = context.where;
    const Settings s = settings_params().read(params, context.where);
    SegmenterConfig c = s.config;
    c.model = s.model;
    c.window = s.window;
    segmenter_ = WindowSegmenter(c);
    if (context.pipeline) {
      task_ = context.pipeline->task;
      for (const auto& a : context.pipeline->actions) actions_.push_back(a.name);
      features_ = context.pipeline->classifier_features();
      if (features_.empty())
        throw InputError(where_,
                         "opencv_ml_window needs classifier features: declare some with "
                         "`use: classifier` or `use: both`");
    }
    const std::string& file = s.model_file;
    if (!file.empty()) {
      std::filesystem::path path = file;
      if (path.is_relative()) path = context.base_dir / path;
      std::error_code ec;
      if (!std::filesystem::exists(path, ec))
        throw InputError(where_, "opencv_ml_window: model file " + path.string() +
                                     " not found (write it with `ilbert train-segmenter "
                                     "PIPELINE --demos DIR --out FILE`)");
      load(path);
    }
  }

  Segmentation segment(const FeatureSeries& features, const Recording& recording) override {
    return segmenter_.segment(features, recording.dir.string());
  }

  bool trainable() const override { return true; }

  void train(const std::vector<LabelledSeries>& examples) override {
    std::vector<std::string> actions = actions_;
    if (actions.empty()) {  // outside a pipeline: the labels' actions, in order of appearance
      for (const auto& e : examples)
        for (const auto& s : e.labels)
          if (std::find(actions.begin(), actions.end(), s.action) == actions.end())
            actions.push_back(s.action);
    }
    segmenter_.train(examples, actions);
  }

  void load(const std::filesystem::path& file) override {
    segmenter_.load(file, task_, features_);
    if (actions_.empty()) return;
    std::set<std::string> known(actions_.begin(), actions_.end());
    known.insert(segmenter_.config().idle_class);
    for (const auto& c : segmenter_.classes())
      if (!known.count(c))
        throw InputError(SourceLocation{file.string()},
                         "segmenter model class '" + c + "' is not an action of the pipeline");
  }

  void save(const std::filesystem::path& file) const override { segmenter_.save(file, task_); }

 private:
  SourceLocation where_;
  std::string task_;
  std::vector<std::string> actions_, features_;
  WindowSegmenter segmenter_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(OpencvMlWindow, "opencv_ml_window", "1.0.0", settings_params())
