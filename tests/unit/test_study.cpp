// `ilbert eval study` and `eval merge` (issue 13) on a small cohort: every
// figure written beside the paper's, shards merged into the full run's bytes,
// and the input errors.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ilbert/study.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

std::string trash_pipeline() {
  return (test::source_dir() / "pipelines" / "trash_disposal.yaml").string();
}

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Three participants and one more for Table 2; two of the eight classifiers
// (the study's and the fastest) keep the test short.
const std::string kSmall = " --participants 3 --extended 1 --seed 5 --models decision_tree";

/// The full run, once per test binary run.
const fs::path& full_run() {
  static test::TempDir dir("study-full");
  static const bool made = [] {
    const auto r = test::run_cli("--json eval study " + trash_pipeline() + kSmall + " --out " +
                                 (dir / "full").string());
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    return true;
  }();
  (void)made;
  static const fs::path path = dir / "full";
  return path;
}

}  // namespace

TEST_CASE("eval study: every figure of the small cohort, beside the paper's", "[study][cli]") {
  const fs::path& out = full_run();
  const StudyResults r = parse_study_results(slurp(out / "results.json"), "results.json");
  REQUIRE(r.rows.size() == 3);
  CHECK(r.models == std::vector<std::string>{"decision_tree", "svm_poly3"});
  // Table 1: 2 models x 3 folds; Table 2: 2 models x 4 folds.
  CHECK(r.folds.size() == 2 * 3 + 2 * 4);
  int bt_true = 0, bt_classifier = 0, bt_classifier_built = 0;
  for (const auto& p : r.rows) {
    INFO(p.id << " " << p.bt_true_reason << " / " << p.bt_classifier_reason);
    CHECK(p.demos == 3);
    CHECK(p.demos_exact <= p.demos);
    CHECK(p.model_used != "none");
    CHECK(p.first.ran);
    CHECK(p.second.ran);
    CHECK(p.second.start_seed != p.first.start_seed);
    CHECK(p.reactivity.size() == 1);
    CHECK(p.extension.ran);
    // The lid on the can: an unseen state only extra demonstrations resolve.
    CHECK(p.extension.grown > 0);
    // The true labels' tree from the classifier's labels is a built tree
    // (the paper's criterion), and needs a tree from the true labels.
    if (p.bt_classifier) CHECK(p.bt_true);
    if (p.bt_classifier) CHECK(p.bt_classifier_built);
    bt_classifier_built += p.bt_classifier_built;
    CHECK(p.bt_true == p.bt_true_reason.empty());
    bt_true += p.bt_true;
    bt_classifier += p.bt_classifier;
  }
  for (const auto& f : r.folds) {
    CHECK(f.test.f1 > 0.3);
    CHECK(f.test.f1 <= 1.0);
    CHECK(f.demos == 3);
  }
  const std::string md = slurp(out / "results.md");
  for (const char* section :
       {"## The project's aims", "## Figure 7A", "## Table 1", "## Table 2", "## Table 4",
        "## Figure 10", "## Figure 11", "| BT built from true labels | "})
    CHECK(md.find(section) != std::string::npos);
  CHECK(md.find("| BT built from true labels | " + std::to_string(bt_true) +
                "/3 | >= 3/3 | "
                "14/20 |") != std::string::npos);
  CHECK(md.find("| BT built from classifier labels | " + std::to_string(bt_classifier_built) +
                "/3 | >= 3/3 | 10/20 |") != std::string::npos);
  CHECK(md.find("| BT from classifier labels = the tree from the true labels | " +
                std::to_string(bt_classifier) + "/3 | >= 3/3 | | ") != std::string::npos);
  // Both criteria are defined where they are reported.
  CHECK(md.find("the paper's criterion") != std::string::npos);
  CHECK(md.find("*= the true labels' tree*") != std::string::npos);
  CHECK(md.find("| pre-conditions | ") != std::string::npos);
  CHECK(md.find("| svm_poly3 | ") != std::string::npos);
  CHECK(md.find("0.856 |") != std::string::npos);  // the paper's F1 of svm_poly3 (Table 1)
  for (const char* svg : {"figure7a.svg", "table4.svg", "figure10.svg"}) {
    const std::string s = slurp(out / svg);
    CHECK(s.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0) == 0);
    CHECK(s.find("<rect") != std::string::npos);
    CHECK(s.find("paper") != std::string::npos);
  }
}

TEST_CASE("eval study: shards 1/2 and 2/2 merge into the full run, byte for byte", "[study][cli]") {
  test::TempDir dir("study-shards");
  for (const char* shard : {"1/2", "2/2"}) {
    const auto r =
        test::run_cli("--json eval study " + trash_pipeline() + kSmall + " --shard " + shard +
                      " --threads 1 --out " + (dir / (std::string("shard") + shard[0])).string());
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
  }
  const StudyResults one =
      parse_study_results(slurp(dir / "shard1" / "results.json"), "shard1/results.json");
  CHECK(one.rows.size() == 2);  // participants 1-2 of 3
  CHECK(one.shard == 1);
  const std::string shards = (dir / "shard1").string() + " " + (dir / "shard2").string();
  // A missing shard is named, not merged into a smaller study.
  auto missing = test::run_cli("eval merge " + (dir / "shard1").string() + " --out " +
                               (dir / "partial").string());
  CHECK(missing.exit_code == 2);
  CHECK(missing.err.find("in no shard") != std::string::npos);
  auto twice = test::run_cli("eval merge " + shards + " " + (dir / "shard1").string() + " --out " +
                             (dir / "twice").string());
  CHECK(twice.exit_code == 2);
  CHECK(twice.err.find("also in another shard") != std::string::npos);

  const auto r = test::run_cli("eval merge " + shards + " --out " + (dir / "merged").string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  for (const char* file :
       {"results.json", "results.md", "figure7a.svg", "table4.svg", "figure10.svg"}) {
    INFO(file);
    CHECK(slurp(dir / "merged" / file) == slurp(full_run() / file));
  }
}

TEST_CASE("eval study: input errors exit 2 with the place", "[study][cli]") {
  test::TempDir dir("study-errors");
  // No study block: the classifier pipeline has none.
  const std::string classifier =
      (test::source_dir() / "pipelines" / "trash_disposal_classifier.yaml").string();
  auto r = test::run_cli("eval study " + classifier + " --out " + (dir / "a").string());
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("trash_disposal_classifier.yaml: the pipeline has no `study:` block") !=
        std::string::npos);
  r = test::run_cli("eval study " + trash_pipeline() + " --shard 3/2 --out " +
                    (dir / "b").string());
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("--shard '3/2'") != std::string::npos);
  r = test::run_cli("eval study " + trash_pipeline() + " --models nope --out " +
                    (dir / "c").string());
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("model 'nope'") != std::string::npos);

  // A study block with an unknown key, and one naming a missing scenario.
  const std::string text = slurp(trash_pipeline());
  for (const auto& [change, expected] :
       {std::pair{std::string("  demos_per_participant: 3\n  colour: red\n"),
                  std::string("colour")},
        std::pair{std::string("  demos_per_participant: 3\n"), std::string()}}) {
    std::string edited = text;
    const std::string from = "  demos_per_participant: 3\n";
    edited.replace(edited.find(from), from.size(), change);
    if (expected.empty()) {
      const std::string scenario = "reactivity: {scenario: reactivity_drop";
      edited.replace(edited.find(scenario), scenario.size(),
                     "reactivity: {scenario: no_such_scenario");
    }
    const fs::path copy =
        dir / "pipelines" / ("study_edit_" + std::to_string(expected.size()) + ".yaml");
    fs::create_directories(copy.parent_path());
    fs::copy(test::source_dir() / "pipelines" / "worlds", dir / "pipelines" / "worlds",
             fs::copy_options::recursive | fs::copy_options::skip_existing);
    std::ofstream(copy) << edited;
    r = test::run_cli("eval study " + copy.string() + " --out " + (dir / "d").string());
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find(copy.filename().string() + ":") != std::string::npos);
    CHECK(r.err.find(expected.empty() ? "'no_such_scenario' is not a scenario" : expected) !=
          std::string::npos);
  }
}
