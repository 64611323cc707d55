// The learned segmentation end to end (paper §4.3.1-§4.3.2) on a synthetic
// pilot-study cohort: leave-one-participant-out figures of the SVM (poly 3),
// the decoder against the per-frame argmax, the classifier feeding the
// learner in `ilbert run`, and the bad-model errors.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ilbert/files.hpp"
#include "support/test_util.hpp"

using namespace ilbert;

namespace {

std::string classifier_pipeline() {
  return (test::source_dir() / "pipelines" / "trash_disposal_classifier.yaml").string();
}

/// A cohort of the pilot mixture (§4.2), written once per test run.
const std::filesystem::path& pilot_cohort() {
  static test::TempDir dir("segmentation-cohort");
  static const bool made = [] {
    const auto r =
        test::run_cli("--json demos " + classifier_pipeline() + " --out " +
                      (dir / "cohort").string() + " --participants 7 --seed 31 --profile pilot");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    return true;
  }();
  (void)made;
  static const std::filesystem::path path = dir / "cohort";
  return path;
}

}  // namespace

TEST_CASE("eval segmentation: SVM poly 3 F1 >= 0.85 held out, the decoder's sequences beat argmax",
          "[segmentation][cli]") {
  test::TempDir out("segmentation-eval");
  const auto r = test::run_cli("--json eval segmentation " + classifier_pipeline() + " --demos " +
                               pilot_cohort().string() + " --models svm_poly3 --svg " +
                               (out / "confusion.svg").string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["participants"] == 7);
  REQUIRE(j["models"].size() == 1);
  const auto& m = j["models"][0];
  INFO(m.dump());
  CHECK(m["model"] == "svm_poly3");
  CHECK(m["test"]["f1"].get<double>() >= 0.85);  // the paper: 0.856 (Table 1)
  const double decoded = m["sequence_exact"]["decoded"], argmax = m["sequence_exact"]["argmax"];
  CHECK(decoded >= 0.95);
  CHECK(argmax < decoded);
  CHECK(m["participants_exact"]["decoded"].get<double>() >=
        m["participants_exact"]["argmax"].get<double>());
  for (const char* col : {"accuracy", "f1", "precision", "recall"}) {
    CHECK(m["train"][col].get<double>() > 0.5);
    CHECK(m["test"][col].get<double>() <= 1.0);
  }
  const std::string svg = read_file(out / "confusion.svg");
  CHECK(svg.find("<svg") == 0);
  CHECK(svg.find("move_to_trash") != std::string::npos);
}

TEST_CASE(
    "train-segmenter writes a model that `ilbert run` segments with and still disposes of "
    "the trash",
    "[segmentation][cli]") {
  test::TempDir dir("segmentation-run");
  const auto model = dir / "svm.yml";
  const auto t = test::run_cli("--json train-segmenter " + classifier_pipeline() + " --demos " +
                               pilot_cohort().string() + " --out " + model.string());
  INFO(t.err);
  REQUIRE(t.exit_code == 0);
  CHECK(nlohmann::json::parse(t.out)["demonstrations"] == 21);
  // The shipped pipeline, pointed at the new model.
  std::string text = read_file(classifier_pipeline());
  const std::string shipped = "model_file: models/trash_disposal_svm_poly3.yml";
  REQUIRE(text.find(shipped) != std::string::npos);
  text.replace(text.find(shipped), shipped.size(), "model_file: " + model.string());
  text.replace(text.find("world: worlds/"), 14,
               "world: " + (test::source_dir() / "pipelines" / "worlds").string() + "/");
  test::write_text(dir / "p.yaml", text);
  const auto r =
      test::run_cli("--json run " + (dir / "p.yaml").string() + " --out " + (dir / "run").string());
  INFO(r.err);
  INFO(r.out);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["execution"]["success"] == true);
  CHECK(j["actions"].size() >= 4);
}

TEST_CASE("the shipped classifier pipeline validates and runs to success", "[segmentation][cli]") {
  test::TempDir dir("segmentation-shipped");
  const auto v = test::run_cli("validate " + classifier_pipeline());
  INFO(v.err);
  CHECK(v.exit_code == 0);
  const auto r =
      test::run_cli("--json run " + classifier_pipeline() + " --out " + (dir / "run").string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(nlohmann::json::parse(r.out)["execution"]["success"] == true);
}

TEST_CASE("a segmenter model from another pipeline or a corrupt one is a clear error, exit 2",
          "[segmentation][cli]") {
  test::TempDir dir("segmentation-bad");
  const std::string base = read_file(classifier_pipeline());
  auto variant = [&](const std::string& model, bool fewer_features) {
    std::string text = base;
    const std::string shipped = "model_file: models/trash_disposal_svm_poly3.yml";
    REQUIRE(text.find(shipped) != std::string::npos);
    text.replace(text.find(shipped), shipped.size(), "model_file: " + model);
    text.replace(text.find("world: worlds/"), 14,
                 "world: " + (test::source_dir() / "pipelines" / "worlds").string() + "/");
    if (fewer_features) {  // another pipeline: the trash velocity is no classifier feature
      const std::string line =
          "  - {name: vel_trash, kind: velocity, of: [trash], use: classifier, says: \"how fast "
          "the trash moves\"}\n";
      REQUIRE(text.find(line) != std::string::npos);
      text.erase(text.find(line), line.size());
    }
    return text;
  };
  const auto model = dir / "full.yml";
  const auto t = test::run_cli("train-segmenter " + classifier_pipeline() + " --demos " +
                               pilot_cohort().string() + " --out " + model.string() +
                               " --classifier decision_tree");
  INFO(t.err);
  REQUIRE(t.exit_code == 0);
  test::write_text(dir / "fewer.yaml", variant(model.string(), true));
  auto r = test::run_cli("validate " + (dir / "fewer.yaml").string());
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("full.yml") && Catch::Contains("trained on the features"));

  test::write_text(dir / "corrupt.yml", read_file(model).substr(0, 400));
  test::write_text(dir / "corrupt.yaml", variant((dir / "corrupt.yml").string(), false));
  r = test::run_cli("validate " + (dir / "corrupt.yaml").string());
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("corrupt.yml") && Catch::Contains("corrupt"));

  test::write_text(dir / "missing.yaml", variant((dir / "none.yml").string(), false));
  r = test::run_cli("validate " + (dir / "missing.yaml").string());
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("train-segmenter"));

  // Evaluating a pipeline whose segmenter cannot be trained.
  r = test::run_cli("eval segmentation " +
                    (test::source_dir() / "pipelines" / "trash_disposal.yaml").string() +
                    " --demos " + pilot_cohort().string() + " --models svm_poly3");
  CHECK(r.exit_code == 2);
}

TEST_CASE("the decoder never makes a classifier's exact sequences worse than its argmax",
          "[segmentation][cli][decoder]") {
  // All eight classifiers of Table 1 on a small cohort, trained on small
  // balanced sets so the test stays fast. Uncalibrated, the logistic
  // regression's nearly flat scores lost to the length and order priors
  // (decoded exact sequences 0 where the argmax had most right).
  test::TempDir dir("segmentation-decoder");
  std::string text = read_file(classifier_pipeline());
  const std::string params =
      "params: {classifier: svm_poly3, model_file: models/trash_disposal_svm_poly3.yml}";
  REQUIRE(text.find(params) != std::string::npos);
  text.replace(text.find(params), params.size(),
               "params: {samples_per_class: 150, forest_trees: 20, mlp_hidden: [16], "
               "max_iterations: 100}");
  text.replace(text.find("world: worlds/"), 14,
               "world: " + (test::source_dir() / "pipelines" / "worlds").string() + "/");
  test::write_text(dir / "p.yaml", text);
  const auto c =
      test::run_cli("demos " + (dir / "p.yaml").string() + " --out " + (dir / "cohort").string() +
                    " --participants 3 --seed 4711 --profile pilot");
  REQUIRE(c.exit_code == 0);
  const auto r = test::run_cli("--json eval segmentation " + (dir / "p.yaml").string() +
                               " --demos " + (dir / "cohort").string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  REQUIRE(j["models"].size() == 8);
  for (const auto& m : j["models"]) {
    INFO(m["model"] << ": exact sequences " << m["sequence_exact"].dump() << ", decoded F1 "
                    << m["test_decoded"]["f1"] << ", argmax F1 " << m["test"]["f1"]);
    CHECK(m["sequence_exact"]["decoded"].get<double>() >=
          m["sequence_exact"]["argmax"].get<double>());
    CHECK(m["participants_exact"]["decoded"].get<double>() >=
          m["participants_exact"]["argmax"].get<double>());
  }
}
