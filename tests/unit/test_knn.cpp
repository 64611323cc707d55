// The matrix-product k-NN of opencv_ml_window (knn.hpp) against OpenCV's
// brute-force KNearest, which it replaces in scores(): the same neighbours,
// distances and order, ties included, and the same k-NN scores after a model
// file round trip.
#include <catch2/catch.hpp>
#include <opencv2/ml.hpp>
#include <random>

#include "opencv_ml_window/classifiers.hpp"
#include "opencv_ml_window/knn.hpp"

using namespace ilbert::segmentation;

namespace {

/// z-scored-like rows in clusters, many of them repeated (class balancing
/// draws rows with replacement, so equal distances are the rule, not the
/// exception), and queries that sit on training rows.
struct Data {
  cv::Mat train, queries;
  std::vector<int> labels;
};

Data clustered(int rows, int dims, int classes, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  std::uniform_int_distribution<int> pick(0, rows - 1);
  Data d;
  d.train.create(rows, dims, CV_32F);
  for (int r = 0; r < rows; ++r) {
    const int c = r % classes;
    d.labels.push_back(c);
    for (int j = 0; j < dims; ++j) d.train.at<float>(r, j) = 0.8f * c + noise(rng);
  }
  for (int r = 0; r < rows / 3; ++r) d.train.row(pick(rng)).copyTo(d.train.row(pick(rng)));
  d.queries.create(rows / 2, dims, CV_32F);
  for (int r = 0; r < d.queries.rows; ++r) {
    if (r % 4 == 0) {
      d.train.row(pick(rng)).copyTo(d.queries.row(r));  // distance 0, maybe to several rows
      continue;
    }
    for (int j = 0; j < dims; ++j) d.queries.at<float>(r, j) = 2.0f * noise(rng);
  }
  return d;
}

}  // namespace

TEST_CASE("matrix-product k-NN finds OpenCV's neighbours, ties and order included",
          "[segmentation][knn]") {
  // 88 columns: the trash task's 8 features in an 11-frame window.
  for (const auto& [rows, dims, k] :
       {std::tuple{600, 88, 5}, std::tuple{400, 132, 5}, std::tuple{300, 7, 5},
        std::tuple{200, 3, 1}, std::tuple{50, 132, 50}}) {
    const Data d = clustered(rows, dims, 9, 17u + static_cast<unsigned>(dims));
    cv::Mat responses(rows, 1, CV_32F);
    for (int r = 0; r < rows; ++r) responses.at<float>(r) = static_cast<float>(r);  // row index
    auto knn = cv::ml::KNearest::create();
    knn->setAlgorithmType(cv::ml::KNearest::BRUTE_FORCE);
    knn->train(d.train, cv::ml::ROW_SAMPLE, responses);
    cv::Mat result, opencv_rows, opencv_dists;
    knn->findNearest(d.queries, k, result, opencv_rows, opencv_dists);

    const NearestNeighbours fast(d.train);
    const auto found = fast.find(d.queries, k);
    REQUIRE(found.rows() == d.queries.rows);
    REQUIRE(found.cols() == k);
    int ties = 0;
    for (int q = 0; q < d.queries.rows; ++q)
      for (int j = 0; j < k; ++j) {
        INFO("rows " << rows << " dims " << dims << " query " << q << " neighbour " << j);
        CHECK(found(q, j) == static_cast<int>(opencv_rows.at<float>(q, j)));
        if (j > 0 && opencv_dists.at<float>(q, j) == opencv_dists.at<float>(q, j - 1)) ++ties;
      }
    if (dims >= 88) CHECK(ties > 0);  // the repeated rows did make ties
  }
}

TEST_CASE("k-NN scores are OpenCV's neighbour votes, also after a model file round trip",
          "[segmentation][knn]") {
  const Data d = clustered(900, 88, 9, 5);
  ModelParams p;
  p.kind = ModelKind::Knn;
  FrameClassifier model(p);
  model.train(d.train, d.labels, 9);
  const Eigen::MatrixXf s = model.scores(d.queries);

  cv::Mat float_labels(static_cast<int>(d.labels.size()), 1, CV_32F);
  for (int r = 0; r < float_labels.rows; ++r) float_labels.at<float>(r) = d.labels[r];
  auto knn = cv::ml::KNearest::create();
  knn->train(d.train, cv::ml::ROW_SAMPLE, float_labels);
  cv::Mat result, votes;
  knn->findNearest(d.queries, p.knn_k, result, votes);
  for (int q = 0; q < d.queries.rows; ++q) {
    Eigen::VectorXf count = Eigen::VectorXf::Zero(9);
    for (int j = 0; j < p.knn_k; ++j) count[static_cast<int>(votes.at<float>(q, j))] += 1;
    // scores(): votes / k with a floor, each row normalised: the ranking of
    // the classes is the ranking of the votes.
    for (int a = 0; a < 9; ++a)
      for (int b = 0; b < 9; ++b)
        if (count[a] > count[b])
          CHECK(s(q, a) > s(q, b));
        else if (count[a] == count[b])
          CHECK(s(q, a) == s(q, b));
  }

  cv::FileStorage out(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  out << "classifier"
      << "{";
  model.write(out);
  out << "}";
  cv::FileStorage in(out.releaseAndGetString(), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  FrameClassifier loaded;
  loaded.read(in["classifier"]);
  CHECK(loaded.scores(d.queries) == s);
}
