// Every shipped pipeline (pipelines/*.yaml, found at run time: a new file is
// picked up without editing this test) validates, and `ilbert run` learns and
// executes it end to end, with and without its simulated teacher, reporting
// the tree's status, the ground-truth check and (with the teacher) the
// questions asked. A task learned from labelled demonstrations (the
// ground_truth_labels segmenter, the issue-12 figures) must succeed on seeds
// 3 and 20, among those that failed before the noise margin, the relevance on
// measured values and the order-free planning (docs/tasks.md); the others
// run seed 1. The 20-seed
// figures of docs/tasks.md come from the same command over seeds 1..20.
// Pipelines whose demonstrations are rendered RGB-D recordings run in their
// own ctest (rgbd_run, minutes).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ilbert/pipeline.hpp"
#include "support/svg_check.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {
std::vector<fs::path> shipped_pipelines() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(test::source_dir() / "pipelines"))
    if (e.path().extension() == ".yaml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

bool rendered(const fs::path& file) {
  const Pipeline p = load_pipeline(file, nullptr);
  const StageSpec* demos = p.stage("demos");
  return demos && demos->plugin == "synthetic_rgbd";
}

bool labelled(const fs::path& file) {
  const Pipeline p = load_pipeline(file, nullptr);
  const StageSpec* segmenter = p.stage("segmenter");
  return segmenter && segmenter->plugin == "ground_truth_labels";
}
}  // namespace

TEST_CASE("every pipeline in pipelines/ validates and runs end to end", "[pipelines]") {
  const auto files = shipped_pipelines();
  REQUIRE(files.size() >= 6);  // trash x3, tower, sort, clear_table
  CHECK(std::find(files.begin(), files.end(),
                  test::source_dir() / "pipelines" / "clear_table.yaml") != files.end());
  for (const auto& file : files) {
    const auto v = test::run_cli("validate '" + file.string() + "'");
    INFO(file.filename() << ": " << v.out << v.err);
    CHECK(v.exit_code == 0);
    if (rendered(file)) continue;
    // Labelled tasks on two seeds that failed before, which they must pass;
    // the others (a trained segmenter) on seed 1, as before.
    const bool must_succeed = labelled(file);
    const std::vector<std::string> seeds =
        must_succeed ? std::vector<std::string>{"3", "20"} : std::vector<std::string>{"1"};
    for (const std::string& seed : seeds)
      for (const char* teacher : {"--no-teacher", ""}) {
        test::TempDir dir("pipelines");
        const auto r = test::run_cli("run '" + file.string() + "' --seed " + seed + " --json " +
                                     teacher + " --out '" + dir.path().string() + "'");
        INFO(file.filename() << " seed " << seed << " " << teacher << ": " << r.out.substr(0, 600)
                             << r.err.substr(0, 600));
        if (must_succeed) CHECK(r.exit_code == 0);
        // 0: the tree succeeded and the check held; 1: the task failed; never
        // 2 (bad input) or a crash.
        REQUIRE((r.exit_code == 0 || r.exit_code == 1));
        const auto j = nlohmann::json::parse(r.out);
        if (!j.contains("execution")) {  // no tree could be built: said why, in one line
          CHECK(r.exit_code == 1);
          REQUIRE(j.contains("errors"));
          CHECK(!j["errors"].empty());
          continue;
        }
        const auto& e = j["execution"];
        CHECK(e.contains("tree_status"));
        if (std::string(teacher).empty()) CHECK(j.contains("questions"));
        CHECK((r.exit_code == 0) == (e["tree_status"] == "SUCCESS" && e["success"] == true));
        CHECK(fs::exists(dir.path() / "model" / "bt.xml"));
        // The picture of its tree fits a page: 1:3 to 3:1, no label over another.
        const auto drawing =
            test::measure_tree_svg(test::read_text(dir.path() / "model" / "bt.svg"));
        INFO("bt.svg " << drawing.width << " x " << drawing.height << ": "
                       << (drawing.problems.empty() ? "" : drawing.problems.front()));
        CHECK(drawing.boxes > 0);
        CHECK(drawing.problems.empty());
        CHECK(drawing.aspect() >= 1.0 / 3);
        CHECK(drawing.aspect() <= 3.0);
      }
  }
}

TEST_CASE("every labelled pipeline learns from people's demonstrations and runs with its teacher",
          "[pipelines][humanlike]") {
  // Issue 24: the humanlike cohort on seeds 1 and 2 with the simulated
  // teacher. Every labelled pipeline must learn a tree (no stop at learn
  // time) and end its run without giving up. Success is required where the
  // 20-seed figure of docs/tasks.md meets the aim (18 / 20): trash_disposal
  // and pick_place; the others are run and reported.
  const std::vector<std::string> meets_aim{"trash_disposal.yaml", "pick_place.yaml"};
  for (const auto& file : shipped_pipelines()) {
    if (rendered(file) || !labelled(file)) continue;
    const bool must_succeed =
        std::find(meets_aim.begin(), meets_aim.end(), file.filename().string()) != meets_aim.end();
    for (const std::string seed : {"1", "2"}) {
      test::TempDir dir("humanlike");
      const auto r = test::run_cli("run '" + file.string() + "' --profile humanlike --seed " +
                                   seed + " --json --out '" + dir.path().string() + "'");
      INFO(file.filename() << " seed " << seed << ": " << r.out.substr(0, 600)
                           << r.err.substr(0, 600));
      REQUIRE((r.exit_code == 0 || r.exit_code == 1));
      const auto j = nlohmann::json::parse(r.out);
      REQUIRE(j.contains("execution"));  // a tree was learned
      CHECK(j["gave_up"] == false);
      if (load_pipeline(file, nullptr).execution.rehearse)
        CHECK(j["rehearsal"]["supported"] == true);
      if (must_succeed) CHECK(r.exit_code == 0);
    }
  }
}
