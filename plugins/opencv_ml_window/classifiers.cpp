// The eight classifiers of Tables 1-2 on OpenCV's ml module. Every model also
// yields per-class scores (the decoder needs more than the argmax): SVMs
// soft one-vs-one votes from their decision values, logistic regression its
// one-vs-rest sigmoids, the networks their outputs, k-NN and the forest the
// share of neighbours / trees per class, the single tree its leaf's class.
#include "opencv_ml_window/classifiers.hpp"

#include <algorithm>
#include <cfloat>
#include <climits>
#include <cmath>
#include <mutex>
#include <opencv2/ml.hpp>
#include <stdexcept>

#include <dlfcn.h>

#include "opencv_ml_window/knn.hpp"

namespace ilbert::segmentation {

namespace ml = cv::ml;

namespace {

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

Eigen::Map<const RowMatrixF> as_eigen(const cv::Mat& m) {
  CV_Assert(m.type() == CV_32F && m.isContinuous());
  return Eigen::Map<const RowMatrixF>(m.ptr<float>(), m.rows, m.cols);
}

// A one-hot decision as a distribution: the decoder may still overrule it.
constexpr float kOneHotFloor = 0.02f;

void normalise_rows(Eigen::MatrixXf& s) {
  for (long r = 0; r < s.rows(); ++r) {
    const float sum = s.row(r).sum();
    if (sum > 0)
      s.row(r) /= sum;
    else
      s.row(r).setConstant(1.0f / static_cast<float>(s.cols()));
  }
}

// OpenCV's ml module does its matrix products (the networks' layers,
// logistic regression's gradient) through the system BLAS: OpenBLAS where
// installed (`make setup` installs it; Debian's default, the reference BLAS,
// is 4-6x slower on these models). The study and `eval segmentation` already
// train one fold per core, so OpenBLAS's own threads would only oversubscribe
// the cores: it runs in the calling thread. Any other BLAS is left alone.
void single_threaded_blas() {
  static std::once_flag once;
  std::call_once(once, [] {
    void* blas = dlopen("libblas.so.3", RTLD_NOW | RTLD_NOLOAD);
    if (!blas) return;
    using SetThreads = void (*)(int);
    if (auto set = reinterpret_cast<SetThreads>(dlsym(blas, "openblas_set_num_threads"))) set(1);
    dlclose(blas);
  });
}

}  // namespace

struct FrameClassifier::Impl {
  cv::Ptr<ml::StatModel> model;
  std::vector<int> present;  // class labels seen in training, ascending (OpenCV's order)
  // SVM decision functions, evaluated as two matrix products: kernel values
  // against every support vector, then alpha-weighted sums per class pair.
  RowMatrixF support_vectors;  // n_sv x dims
  Eigen::MatrixXf alpha;       // n_df x n_sv
  Eigen::VectorXf rho;         // n_df
  float gamma = 1, coef0 = 0;
  bool poly = false;
  RowMatrixF thetas;  // logistic regression: rows x (1 + dims)
  // k-NN: OpenCV's brute-force search is one distance loop per query and
  // training row; the same neighbours come from matrix products (knn.hpp).
  NearestNeighbours knn;
  std::vector<int> knn_labels;  // per training row
};

const std::vector<std::string>& model_kind_names() {
  static const std::vector<std::string> names = {
      "logistic_regression", "perceptron",    "linear_svm", "svm_poly3", "knn",
      "decision_tree",       "random_forest", "mlp"};
  return names;
}

const std::string& model_kind_name(ModelKind kind) {
  return model_kind_names().at(static_cast<int>(kind));
}

std::optional<ModelKind> parse_model_kind(const std::string& name) {
  const auto& names = model_kind_names();
  auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return std::nullopt;
  return static_cast<ModelKind>(it - names.begin());
}

FrameClassifier::FrameClassifier() : impl_(std::make_unique<Impl>()) { single_threaded_blas(); }
FrameClassifier::FrameClassifier(ModelParams params)
    : params_(std::move(params)), impl_(std::make_unique<Impl>()) {
  single_threaded_blas();
}
FrameClassifier::~FrameClassifier() = default;
FrameClassifier::FrameClassifier(FrameClassifier&&) noexcept = default;
FrameClassifier& FrameClassifier::operator=(FrameClassifier&&) noexcept = default;

bool FrameClassifier::trained() const { return impl_->model && impl_->model->isTrained(); }

void FrameClassifier::train(const cv::Mat& samples, const std::vector<int>& labels, int classes) {
  CV_Assert(samples.rows == static_cast<int>(labels.size()) && samples.type() == CV_32F);
  classes_ = classes;
  impl_->present = labels;
  std::sort(impl_->present.begin(), impl_->present.end());
  impl_->present.erase(std::unique(impl_->present.begin(), impl_->present.end()),
                       impl_->present.end());
  if (impl_->present.size() < 2)
    throw std::runtime_error("the training set shows fewer than two classes");
  cv::theRNG().state = params_.seed;  // ANN_MLP's initial weights, the forest's bootstraps
  const int dims = samples.cols;
  cv::Mat int_labels(static_cast<int>(labels.size()), 1, CV_32S);
  for (int r = 0; r < int_labels.rows; ++r) int_labels.at<int>(r) = labels[r];
  cv::Mat float_labels;
  int_labels.convertTo(float_labels, CV_32F);
  auto network = [&](std::vector<int> hidden) {
    auto mlp = ml::ANN_MLP::create();
    std::vector<int> layers{dims};
    layers.insert(layers.end(), hidden.begin(), hidden.end());
    layers.push_back(classes);
    mlp->setLayerSizes(layers);
    mlp->setActivationFunction(ml::ANN_MLP::SIGMOID_SYM, 0, 0);
    mlp->setTrainMethod(ml::ANN_MLP::RPROP, 0.1, FLT_EPSILON);
    mlp->setTermCriteria(cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS,
                                          params_.max_iterations, 1e-6));
    cv::Mat targets = cv::Mat::zeros(samples.rows, classes, CV_32F);
    for (int r = 0; r < samples.rows; ++r) targets.at<float>(r, labels[r]) = 1.0f;
    mlp->train(ml::TrainData::create(samples, ml::ROW_SAMPLE, targets));
    return mlp;
  };
  switch (params_.kind) {
    case ModelKind::LogisticRegression: {
      auto lr = ml::LogisticRegression::create();
      // Small steps: the window repeats each feature 11 times, so the
      // problem is ill-conditioned and larger steps diverge.
      lr->setLearningRate(0.05);
      lr->setIterations(params_.max_iterations);
      lr->setRegularization(ml::LogisticRegression::REG_L2);
      lr->setTrainMethod(ml::LogisticRegression::BATCH);
      lr->train(samples, ml::ROW_SAMPLE, float_labels);
      impl_->model = lr;
      break;
    }
    case ModelKind::Perceptron:
      impl_->model = network({});
      break;
    case ModelKind::Mlp:
      impl_->model = network(params_.mlp_hidden);
      break;
    case ModelKind::LinearSvm:
    case ModelKind::SvmPoly3: {
      auto svm = ml::SVM::create();
      svm->setType(ml::SVM::C_SVC);
      svm->setC(params_.svm_c);
      if (params_.kind == ModelKind::SvmPoly3) {
        svm->setKernel(ml::SVM::POLY);
        svm->setDegree(3);
        svm->setGamma(params_.svm_gamma > 0 ? params_.svm_gamma : 1.0 / dims);
        svm->setCoef0(params_.svm_coef0);
      } else {
        svm->setKernel(ml::SVM::LINEAR);
      }
      svm->setTermCriteria(
          cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100000, 1e-3));
      svm->train(samples, ml::ROW_SAMPLE, int_labels);
      impl_->model = svm;
      break;
    }
    case ModelKind::Knn: {
      auto knn = ml::KNearest::create();
      knn->setDefaultK(params_.knn_k);
      knn->setIsClassifier(true);
      knn->setAlgorithmType(ml::KNearest::BRUTE_FORCE);
      knn->train(samples, ml::ROW_SAMPLE, float_labels);
      impl_->model = knn;
      impl_->knn = NearestNeighbours(samples);
      impl_->knn_labels = labels;
      break;
    }
    case ModelKind::DecisionTree: {
      auto tree = ml::DTrees::create();
      tree->setMaxDepth(params_.tree_max_depth > 0 ? params_.tree_max_depth : INT_MAX);
      tree->setMinSampleCount(2);
      tree->setCVFolds(0);  // no pruning: scikit-learn's default tree, Table 1's train 1.0
      tree->setUseSurrogates(false);
      tree->setUse1SERule(false);
      tree->setTruncatePrunedTree(false);
      tree->train(samples, ml::ROW_SAMPLE, int_labels);
      impl_->model = tree;
      break;
    }
    case ModelKind::RandomForest: {
      auto forest = ml::RTrees::create();
      forest->setMaxDepth(params_.tree_max_depth > 0 ? params_.tree_max_depth : 64);
      forest->setMinSampleCount(2);
      forest->setActiveVarCount(0);  // sqrt(dims) per split
      forest->setCalculateVarImportance(false);
      forest->setTermCriteria(
          cv::TermCriteria(cv::TermCriteria::MAX_ITER, params_.forest_trees, 0));
      forest->train(samples, ml::ROW_SAMPLE, int_labels);
      impl_->model = forest;
      break;
    }
  }
  prepare();
}

void FrameClassifier::prepare() {
  Impl& m = *impl_;
  if (auto svm = m.model.dynamicCast<ml::SVM>()) {
    cv::Mat sv = svm->getSupportVectors();
    if (sv.type() != CV_32F) sv.convertTo(sv, CV_32F);
    m.support_vectors = as_eigen(sv);
    const int k = static_cast<int>(m.present.size());
    const int functions = k * (k - 1) / 2;
    m.alpha = Eigen::MatrixXf::Zero(functions, sv.rows);
    m.rho.resize(functions);
    for (int f = 0; f < functions; ++f) {
      cv::Mat alpha, index;
      m.rho[f] = static_cast<float>(svm->getDecisionFunction(f, alpha, index));
      alpha.convertTo(alpha, CV_64F);
      index.convertTo(index, CV_32S);
      for (int i = 0; i < static_cast<int>(index.total()); ++i)
        m.alpha(f, index.at<int>(i)) += static_cast<float>(alpha.at<double>(i));
    }
    m.poly = svm->getKernelType() == ml::SVM::POLY;
    m.gamma = static_cast<float>(svm->getGamma());
    m.coef0 = static_cast<float>(svm->getCoef0());
  } else if (auto lr = m.model.dynamicCast<ml::LogisticRegression>()) {
    cv::Mat thetas = lr->get_learnt_thetas();
    if (thetas.type() != CV_32F) thetas.convertTo(thetas, CV_32F);
    m.thetas = as_eigen(thetas);
  }
}

Eigen::MatrixXf FrameClassifier::scores(const cv::Mat& samples) const {
  if (!trained()) throw std::logic_error("FrameClassifier::scores before train or read");
  const Impl& m = *impl_;
  const int n = samples.rows;
  Eigen::MatrixXf s = Eigen::MatrixXf::Zero(n, classes_);
  if (n == 0) return s;
  cv::Mat x = samples.isContinuous() ? samples : samples.clone();
  const auto X = as_eigen(x);
  switch (params_.kind) {
    case ModelKind::LinearSvm:
    case ModelKind::SvmPoly3: {
      // OpenCV's kernels: linear <u,v>; poly (gamma <u,v> + coef0)^degree.
      Eigen::MatrixXf kernel = m.support_vectors * X.transpose();  // n_sv x n
      if (m.poly) kernel = (m.gamma * kernel.array() + m.coef0).cube().matrix();
      Eigen::MatrixXf decision = m.alpha * kernel;  // n_df x n
      decision.colwise() -= m.rho;
      const int k = static_cast<int>(m.present.size());
      // OpenCV votes for the pair's first class when the decision is > 0;
      // the soft vote spreads each pair's vote by the logistic of its margin.
      for (int i = 0, f = 0; i < k; ++i)
        for (int j = i + 1; j < k; ++j, ++f)
          for (int r = 0; r < n; ++r) {
            const float p = 1.0f / (1.0f + std::exp(-2.0f * decision(f, r)));
            s(r, m.present[i]) += p;
            s(r, m.present[j]) += 1.0f - p;
          }
      break;
    }
    case ModelKind::LogisticRegression: {
      Eigen::MatrixXf z = (X * m.thetas.rightCols(X.cols()).transpose()).rowwise() +
                          m.thetas.col(0).transpose();  // n x rows
      Eigen::MatrixXf p = (1.0f / (1.0f + (-z.array()).exp())).matrix();
      if (m.thetas.rows() == 1) {  // two classes: one sigmoid for the larger label
        s.col(m.present[1]) = p.col(0);
        s.col(m.present[0]) = (1.0f - p.col(0).array()).matrix();
      } else {
        for (int c = 0; c < static_cast<int>(m.present.size()); ++c) s.col(m.present[c]) = p.col(c);
      }
      break;
    }
    case ModelKind::Perceptron:
    case ModelKind::Mlp: {
      cv::Mat out;
      m.model->predict(x, out);
      for (int r = 0; r < n; ++r)
        for (int c = 0; c < classes_; ++c)
          s(r, c) = std::clamp(out.at<float>(r, c), 0.0f, 1.0f) + 1e-3f;
      break;
    }
    case ModelKind::Knn: {
      const int k = params_.knn_k;
      const auto neighbours = m.knn.find(x, std::min(k, m.knn.rows()));
      for (int r = 0; r < n; ++r)
        for (int j = 0; j < neighbours.cols(); ++j)
          s(r, m.knn_labels[static_cast<std::size_t>(neighbours(r, j))]) += 1.0f;
      s = (s.array() * (1.0f - kOneHotFloor) / k + kOneHotFloor / classes_).matrix();
      break;
    }
    case ModelKind::DecisionTree: {
      cv::Mat out;
      m.model->predict(x, out);
      s.setConstant(kOneHotFloor / classes_);
      for (int r = 0; r < n; ++r)
        s(r, static_cast<int>(std::lround(out.at<float>(r)))) += 1.0f - kOneHotFloor;
      break;
    }
    case ModelKind::RandomForest: {
      cv::Mat votes;
      m.model.dynamicCast<ml::RTrees>()->getVotes(x, votes, 0);
      votes.convertTo(votes, CV_32S);  // row 0: the class labels of the columns
      for (int r = 0; r < n; ++r)
        for (int c = 0; c < votes.cols; ++c)
          s(r, votes.at<int>(0, c)) += static_cast<float>(votes.at<int>(r + 1, c));
      s.array() += 1e-3f;
      break;
    }
  }
  normalise_rows(s);
  return s;
}

std::vector<int> FrameClassifier::opencv_predict(const cv::Mat& samples) const {
  cv::Mat out;
  if (params_.kind == ModelKind::Perceptron || params_.kind == ModelKind::Mlp) {
    impl_->model->predict(samples, out);
    std::vector<int> labels(samples.rows);
    for (int r = 0; r < samples.rows; ++r) {
      cv::Point best;
      cv::minMaxLoc(out.row(r), nullptr, nullptr, nullptr, &best);
      labels[r] = best.x;
    }
    return labels;
  }
  impl_->model->predict(samples, out);
  out.convertTo(out, CV_32F);
  std::vector<int> labels(samples.rows);
  for (int r = 0; r < samples.rows; ++r)
    labels[r] = static_cast<int>(std::lround(out.at<float>(r)));
  return labels;
}

void FrameClassifier::write(cv::FileStorage& fs) const {
  if (!trained()) throw std::logic_error("FrameClassifier::write before train");
  fs << "kind" << model_kind_name(params_.kind);
  fs << "classes" << classes_;
  fs << "present" << impl_->present;
  fs << "knn_k" << params_.knn_k;
  fs << "model"
     << "{";
  impl_->model->write(fs);
  fs << "}";
}

void FrameClassifier::read(const cv::FileNode& node) {
  if (!node.isMap()) throw std::runtime_error("no classifier node");
  const auto kind = parse_model_kind(static_cast<std::string>(node["kind"]));
  if (!kind)
    throw std::runtime_error("unknown classifier kind '" + static_cast<std::string>(node["kind"]) +
                             "'");
  params_.kind = *kind;
  classes_ = static_cast<int>(node["classes"]);
  params_.knn_k = static_cast<int>(node["knn_k"]);
  impl_->present.clear();
  node["present"] >> impl_->present;
  if (classes_ < 2 || impl_->present.size() < 2)
    throw std::runtime_error("the classifier has fewer than two classes");
  for (int c : impl_->present)
    if (c < 0 || c >= classes_) throw std::runtime_error("class label out of range");
  const cv::FileNode model = node["model"];
  if (!model.isMap()) throw std::runtime_error("no OpenCV model node");
  switch (*kind) {
    case ModelKind::LogisticRegression:
      impl_->model = ml::LogisticRegression::create();
      break;
    case ModelKind::Perceptron:
    case ModelKind::Mlp:
      impl_->model = ml::ANN_MLP::create();
      break;
    case ModelKind::LinearSvm:
    case ModelKind::SvmPoly3:
      impl_->model = ml::SVM::create();
      break;
    case ModelKind::Knn:
      impl_->model = ml::KNearest::create();
      break;
    case ModelKind::DecisionTree:
      impl_->model = ml::DTrees::create();
      break;
    case ModelKind::RandomForest:
      impl_->model = ml::RTrees::create();
      break;
  }
  impl_->model->read(model);
  if (!impl_->model->isTrained()) throw std::runtime_error("the OpenCV model is empty");
  if (*kind == ModelKind::Knn) {  // KNearest keeps its rows to itself: read them here
    cv::Mat samples, responses;
    model["samples"] >> samples;
    model["responses"] >> responses;
    if (samples.type() != CV_32F || responses.total() != static_cast<std::size_t>(samples.rows))
      throw std::runtime_error("k-NN samples and responses disagree");
    responses.convertTo(responses, CV_32F);
    impl_->knn = NearestNeighbours(samples);
    impl_->knn_labels.assign(static_cast<std::size_t>(samples.rows), 0);
    for (int r = 0; r < samples.rows; ++r) {
      const int c = static_cast<int>(std::lround(responses.at<float>(r)));
      if (c < 0 || c >= classes_) throw std::runtime_error("k-NN class label out of range");
      impl_->knn_labels[static_cast<std::size_t>(r)] = c;
    }
  }
  prepare();
}

}  // namespace ilbert::segmentation
