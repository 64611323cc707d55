// The paper's eight per-frame classifiers (§4.3.1, Tables 1-2) on OpenCV's ml
// module, each giving class scores per frame (rows sum to 1) for the sequence
// decoder, not only a label.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace ilbert::segmentation {

enum class ModelKind {
  LogisticRegression,
  Perceptron,    // ANN_MLP without hidden layer
  LinearSvm,     // C-SVC, linear kernel
  SvmPoly3,      // C-SVC, polynomial kernel of degree 3 (the paper's best)
  Knn,           // k nearest neighbours
  DecisionTree,  // CART
  RandomForest,
  Mlp  // ANN_MLP with hidden layers
};

/// "logistic_regression", "perceptron", "linear_svm", "svm_poly3", "knn",
/// "decision_tree", "random_forest", "mlp" (Table 1's rows, in order).
const std::vector<std::string>& model_kind_names();
const std::string& model_kind_name(ModelKind kind);
std::optional<ModelKind> parse_model_kind(const std::string& name);

struct ModelParams {
  ModelKind kind = ModelKind::SvmPoly3;
  double svm_c = 1.0;
  double svm_gamma = 0.0;  // 0: 1 / input dimension (scikit-learn's "scale" on z-scored input)
  double svm_coef0 = 1.0;
  int knn_k = 5;
  int tree_max_depth = 0;  // 0: unlimited
  int forest_trees = 100;
  std::vector<int> mlp_hidden = {64};
  int max_iterations = 300;  // logistic regression, perceptron, MLP
  std::uint64_t seed = 1;
};

/// One trained model. Class labels are 0..classes-1; a class absent from the
/// training set scores 0.
class FrameClassifier {
 public:
  FrameClassifier();
  explicit FrameClassifier(ModelParams params);
  ~FrameClassifier();
  FrameClassifier(FrameClassifier&&) noexcept;
  FrameClassifier& operator=(FrameClassifier&&) noexcept;

  const ModelParams& params() const { return params_; }
  bool trained() const;
  int classes() const { return classes_; }

  /// `samples`: rows x dims CV_32F, `labels` one per row. Needs >= 2 classes.
  void train(const cv::Mat& samples, const std::vector<int>& labels, int classes);
  /// rows x classes, each row a distribution over the classes.
  Eigen::MatrixXf scores(const cv::Mat& samples) const;
  /// The plain per-row decision of the underlying OpenCV model (for tests
  /// that check scores() agrees with it).
  std::vector<int> opencv_predict(const cv::Mat& samples) const;

  /// Writes the kind, the class count and the OpenCV model under `name`.
  void write(cv::FileStorage& fs) const;
  /// Reads what write() wrote. Throws cv::Exception or std::runtime_error on
  /// a malformed node (the caller turns it into an InputError).
  void read(const cv::FileNode& node);

 private:
  struct Impl;
  void prepare();  // caches the SVM / LR parameters scores() uses
  ModelParams params_;
  int classes_ = 0;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ilbert::segmentation
