// `eval study` on every shipped task (issue 25): a study on another task than
// the paper's reports that task's actions only and no paper figures, the
// paper's figures come from the trash pipeline's `study.paper` block, its
// errors name their line, and `eval tasks` summarises the studies per task.
#include <algorithm>
#include <catch2/catch.hpp>
#include <fstream>
#include <sstream>

#include "ilbert/study.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

std::string pipeline(const std::string& name) {
  return (test::source_dir() / "pipelines" / (name + ".yaml")).string();
}

// Three participants, one cheap classifier: a few seconds per task.
const std::string kTiny = " --participants 3 --models svm_poly3 --seed 1 --threads 1";

/// A copy of `name`.yaml (its worlds beside it) with `from` replaced by `to`.
fs::path edited_copy(const fs::path& dir, const std::string& name, const std::string& file,
                     const std::string& from, const std::string& to) {
  std::string text = test::read_text(pipeline(name));
  REQUIRE(text.find(from) != std::string::npos);
  text.replace(text.find(from), from.size(), to);
  const fs::path copy = dir / "pipelines" / file;
  fs::create_directories(copy.parent_path());
  fs::copy(test::source_dir() / "pipelines" / "worlds", dir / "pipelines" / "worlds",
           fs::copy_options::recursive | fs::copy_options::skip_existing);
  std::ofstream(copy) << text;
  return copy;
}

/// The 1-based line of `needle`'s first occurrence in `text`.
int line_of(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  REQUIRE(at != std::string::npos);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

}  // namespace

TEST_CASE("eval study on tower: tower-only tables and no paper column", "[study][cli][tasks]") {
  test::TempDir dir("study-tower");
  const auto r = test::run_cli("eval study " + pipeline("tower") + kTiny + " --out " +
                               (dir / "tower").string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const StudyResults res =
      parse_study_results(test::read_text(dir / "tower" / "results.json"), "results.json");
  CHECK(res.task == "tower");
  CHECK(res.reference.empty());
  CHECK(res.rows.size() == 3);
  CHECK(res.actions == std::vector<std::string>{"move_to_b", "grasp_b", "carry_b_onto_a",
                                                "release_b", "move_to_c", "grasp_c",
                                                "carry_c_onto_b", "release_c"});
  const std::string md = test::read_text(dir / "tower" / "results.md");
  CHECK(md.find("# The paper's study in simulation: tower") != std::string::npos);
  CHECK(md.find("(move_to_b, grasp_b, carry_b_onto_a, release_b, move_to_c, grasp_c, "
                "carry_c_onto_b, release_c)") != std::string::npos);
  // Nothing of the trash task: no action, row or figure of it.
  CHECK(md.find("trash") == std::string::npos);
  CHECK(md.find("| goal |") == std::string::npos);
  // No paper column and no paper value anywhere (a paper value is only ever
  // shown under a paper label; a measured mean may well read 4.67 = 14/3).
  CHECK(md.find("The paper reports no figures for this task: no paper column.") !=
        std::string::npos);
  for (const char* column : {"| paper |", "paper acc. test", "paper F1 test", "paper first",
                             "pre paper", "/20", "The paper:", "paper's value"})
    CHECK_THAT(md, !Catch::Contains(column));
  CHECK(md.find("| aim | measured | aim | met |\n|---|---|---|---|\n") != std::string::npos);
  CHECK(md.find("| step | measured | beside it |\n|---|---|---|\n") != std::string::npos);
  CHECK(md.find("| per participant | measured first | measured second |\n|---|---|---|\n") !=
        std::string::npos);
  CHECK(md.find("| action | pre measured | post measured | retries measured |\n") !=
        std::string::npos);
  // Every action row of Table 4 is one of the tower's (or its goal).
  const std::string marker = "| action | pre measured |";
  std::istringstream rows(md.substr(md.find(marker)));
  std::string line;
  std::getline(rows, line);
  std::getline(rows, line);  // the separator
  while (std::getline(rows, line) && line.rfind("| ", 0) == 0) {
    const std::string action = line.substr(2, line.find(" |", 2) - 2);
    INFO(line);
    CHECK((std::find(res.actions.begin(), res.actions.end(), action) != res.actions.end() ||
           action == "goal"));
  }
  // No reactivity or extension scenario on the tower: said, not invented.
  CHECK(md.find("## Figure 10: reactivity\n\nNot run") != std::string::npos);
  CHECK(md.find("## Figure 11: the tree extended to an unseen start state\n\nNot run") !=
        std::string::npos);
  for (const char* svg : {"figure7a.svg", "table4.svg", "figure10.svg"})
    CHECK(test::read_text(dir / "tower" / svg).find("paper") == std::string::npos);

  // eval tasks: one row per study, in the order given.
  const auto t = test::run_cli("eval tasks " + (dir / "tower").string() + " --out " +
                               (dir / "tasks.md").string());
  INFO(t.err);
  REQUIRE(t.exit_code == 0);
  const std::string tasks = test::read_text(dir / "tasks.md");
  CHECK(tasks == study_tasks_markdown({res}));
  CHECK(tasks.find("| task | participants | seed | classifier | BT built from classifier labels "
                   "| BT built from true labels |") != std::string::npos);
  CHECK(tasks.rfind("## Every task: one study each\n", 0) == 0);
  CHECK(tasks.find("\n| tower | 3 | 1 | svm_poly3 | ") != std::string::npos);
  CHECK(tasks.find("| not run | not run |\n") != std::string::npos);
  // eval tasks' input errors: exit 2 naming the file.
  const auto bad = test::run_cli("eval tasks " + (dir / "nowhere").string() + " --out " +
                                 (dir / "t2.md").string());
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("results.json") != std::string::npos);
}

TEST_CASE("eval study on trash: the paper's figures are the study block's", "[study][cli][tasks]") {
  test::TempDir dir("study-paper");
  // The block's figure changed: the report prints the block's, not a copy in code.
  const fs::path copy = edited_copy(dir.path(), "trash_disposal", "trash_edited.yaml",
                                    "      bt_true_labels: 14 ", "      bt_true_labels: 13 ");
  const auto r = test::run_cli("eval study " + copy.string() +
                               " --participants 2 --models svm_poly3 --seed 5 --threads 1 --out " +
                               (dir / "out").string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const StudyResults res = parse_study_results(test::read_text(dir / "out" / "results.json"), "x");
  CHECK(res.reference.participants == 20);
  CHECK(res.reference.figure7a.at("bt_true_labels") == 13);
  CHECK(res.reference.table4.at("move_to_trashcan") == std::vector<int>{14, 2, 2, 1});
  CHECK(res.reference.table1.at("svm_poly3").at("f1_test") == Approx(0.856));
  const std::string md = test::read_text(dir / "out" / "results.md");
  CHECK(md.find("| BT built from true labels | ") != std::string::npos);
  CHECK(md.find(" | lenient: ") != std::string::npos);
  CHECK(md.find(" | 13/20 |\n") != std::string::npos);
  CHECK(md.find("14/20") == std::string::npos);
  CHECK(md.find("| move_to_trashcan | ") != std::string::npos);
  CHECK(md.find(" | 14 / 2 | ") != std::string::npos);
  CHECK(md.find("| per participant | measured first | paper first | measured second | paper "
                "second |") != std::string::npos);
  CHECK(md.find("The paper: one run shown (Figure 10), done.") != std::string::npos);
  CHECK(md.find("0.856 |") != std::string::npos);
}

TEST_CASE("eval study: the paper block's errors name their line and exit 2",
          "[study][cli][tasks]") {
  test::TempDir dir("study-paper-errors");
  struct Edit {
    std::string from, to, expected, at;  // `at`: the text on the line the error names
  };
  const std::vector<Edit> edits = {
      {"      segmentation_exact: 10 ", "      segmentaton_exact: 10 ", "segmentaton_exact",
       "segmentaton_exact"},
      {"    participants: 20\n", "    participants: 20\n    colour: red\n", "colour", "colour"},
      {"grasp_trash: {pre: [7, 3],", "grasp_trash: {pre: [7, 3, 1],", "grasp_trash.pre",
       "[7, 3, 1]"},
      {"svm_poly3: {acc_train: 0.913,", "svm_poly3: {acc_train: high,", "acc_train",
       "acc_train: high"},
      {"      goal: {pre: [5, 5], post: [0, 0]}", "      goal: {pre: [5, 5], psot: [0, 0]}", "psot",
       "psot"}};
  for (std::size_t k = 0; k < edits.size(); ++k) {
    const Edit& e = edits[k];
    const std::string file = "paper_edit_" + std::to_string(k) + ".yaml";
    const fs::path copy = edited_copy(dir.path(), "trash_disposal", file, e.from, e.to);
    const int line = line_of(test::read_text(copy), e.at);
    const auto r =
        test::run_cli("eval study " + copy.string() +
                      " --participants 2 --models svm_poly3 --out " + (dir / "out").string());
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find(file + ":" + std::to_string(line) + ":") != std::string::npos);
    CHECK(r.err.find(e.expected) != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') <= 1);  // one line
  }
}
