// Segmentation on humanlike demonstrations (issue 13): harder than on the
// primitive demonstrators, the decoder's gain over the argmax reported per
// model. Small training sets and four fast models keep it to seconds; the
// full 20 x 3 figures are in docs/segmentation.md.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ilbert/files.hpp"
#include "support/test_util.hpp"

using namespace ilbert;

TEST_CASE("segmentation on a humanlike cohort is harder, the decoder's gain is reported per model",
          "[segmentation][cli][humanlike]") {
  test::TempDir dir("humanlike-segmentation");
  std::string text = read_file(test::source_dir() / "pipelines/trash_disposal_classifier.yaml");
  const std::string params =
      "params: {classifier: svm_poly3, model_file: models/trash_disposal_svm_poly3.yml}";
  REQUIRE(text.find(params) != std::string::npos);
  text.replace(text.find(params), params.size(),
               "params: {samples_per_class: 150, forest_trees: 20, mlp_hidden: [16], "
               "max_iterations: 100}");
  text.replace(text.find("world: worlds/"), 14,
               "world: " + (test::source_dir() / "pipelines" / "worlds").string() + "/");
  test::write_text(dir / "p.yaml", text);
  auto evaluate = [&](const std::string& profile) {
    const auto cohort = dir / profile;
    const auto c =
        test::run_cli("demos " + (dir / "p.yaml").string() + " --out " + cohort.string() +
                      " --participants 3 --seed 4711 --profile " + profile);
    INFO(c.err);
    REQUIRE(c.exit_code == 0);
    const auto r =
        test::run_cli("--json eval segmentation " + (dir / "p.yaml").string() + " --demos " +
                      cohort.string() + " --models linear_svm,svm_poly3,knn,decision_tree");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    return nlohmann::json::parse(r.out);
  };
  const auto human = evaluate("humanlike");
  const auto robot_like = evaluate("pilot");  // the primitive hand, same size and seed
  REQUIRE(human["models"].size() == 4);
  double human_f1 = 0, robot_f1 = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& m = human["models"][k];
    INFO(m["model"] << " humanlike F1 " << m["test"]["f1"] << ", primitive "
                    << robot_like["models"][k]["test"]["f1"]);
    human_f1 += m["test"]["f1"].get<double>() / 4;
    robot_f1 += robot_like["models"][k]["test"]["f1"].get<double>() / 4;
    CHECK(m["test"]["f1"].get<double>() < 0.9);  // no model near-perfect
    const auto& gain = m["decoder_gain"];
    CHECK(gain["f1"].get<double>() ==
          Approx(m["test_decoded"]["f1"].get<double>() - m["test"]["f1"].get<double>()));
    CHECK(gain["sequence_exact"].get<double>() ==
          Approx(m["sequence_exact"]["decoded"].get<double>() -
                 m["sequence_exact"]["argmax"].get<double>()));
    CHECK(gain.contains("participants_exact"));
  }
  CHECK(human_f1 < robot_f1 - 0.03);
  // Measured (seed 4711): humanlike 0.65-0.82, primitive pilot 0.76-0.89.
}
