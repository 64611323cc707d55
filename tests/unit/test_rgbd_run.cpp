// `ilbert run pipelines/trash_disposal_rgbd.yaml` end to end (issue: RGB-D
// extraction): the demonstrations are rendered RGB-D recordings, the poses
// are extracted from their frames by aruco_rgbd, and the tree learned from
// them disposes of the trash. Fewer, smaller frames than the shipped
// pipeline films (960x540 at 15 fps, some 600 frames instead of 1200 at
// 1280x720: 38 s instead of 164): every stage and every file of the run is
// the same, and extraction at full resolution is test_aruco_rgbd.cpp's.
// Still the slowest case: its own ctest entry, hidden from the unit run.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <yaml-cpp/yaml.h>

#include "ilbert/files.hpp"
#include "ilbert/session.hpp"
#include "support/svg_check.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

int files_in(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

/// Every range of `a`'s conditions, by action/side/feature.
std::map<std::string, Range> ranges(const LearnedModel& m) {
  std::map<std::string, Range> out;
  for (const auto& a : m.model.actions) {
    for (const auto& c : a.pre) out[a.name + ".pre." + m.model.features[c.feature]] = c.range;
    for (const auto& c : a.post) out[a.name + ".post." + m.model.features[c.feature]] = c.range;
  }
  return out;
}

}  // namespace

TEST_CASE(
    "ilbert run pipelines/trash_disposal_rgbd.yaml learns from rendered frames a tree that "
    "puts the trash into the can, and with the teacher ends in SUCCESS",
    "[.][rgbd_run]") {
  test::TempDir dir("rgbd-run");
  // The shipped pipeline, its camera at 3/4 of its 1280x720 and its
  // demonstrators filmed at 15 fps.
  YAML::Node p =
      YAML::LoadFile((test::source_dir() / "pipelines/trash_disposal_rgbd.yaml").string());
  p["world"] = (test::source_dir() / "pipelines/worlds/tabletop_trash.yaml").string();
  p["stages"]["demos"]["params"]["camera"]["scale"] = 0.75;
  p["stages"]["demos"]["params"]["demonstrator"]["fps"] = 15;
  YAML::Emitter out;
  out << p;
  test::write_text(dir / "rgbd.yaml", out.c_str());
  const std::string rgbd = (dir / "rgbd.yaml").string();
  const auto run =
      test::run_cli("--json run " + rgbd + " --out " + (dir / "run").string() + " --no-teacher");
  INFO(run.err);
  REQUIRE((run.exit_code == 0 || run.exit_code == 1));
  const auto j = nlohmann::json::parse(run.out);
  INFO(j.dump());
  // The trash is in the can (FCL ground truth). Measured: without help the
  // tree itself then fails, missing G on dis_hand_trash by 0.08 mm as seeds 3
  // and 15 of the pose-track pipeline do (docs/recording.md); no success
  // under the rule "tree SUCCESS and check". The teacher resolves it below.
  CHECK(j["execution"]["check"] == true);
  CHECK(j["ok"] == j["execution"]["success"]);
  CHECK(j["actions"] ==
        nlohmann::json({"move_to_trash", "grasp_trash", "move_to_trashcan", "release_trash"}));
  // Its tree's picture fits a page (as every shipped pipeline's: test_all_pipelines).
  const auto drawing = test::measure_tree_svg(test::read_text(dir / "run" / "model" / "bt.svg"));
  INFO("bt.svg " << drawing.width << " x " << drawing.height);
  CHECK(drawing.problems.empty());
  CHECK(drawing.aspect() >= 1.0 / 3);
  CHECK(drawing.aspect() <= 3.0);
  // The learned model, as learned, for btcpp_equivalence_rgbd (a ctest fixture).
  const fs::path keep = fs::path(ILBERT_BINARY_DIR) / "test-output" / "rgbd_run" / "model";
  fs::remove_all(keep);
  fs::create_directories(keep.parent_path());
  fs::copy(dir / "run" / "model", keep, fs::copy_options::recursive);

  // The recordings hold the frames: one colour and one depth image per frame.
  int recordings = 0;
  for (const auto& e : fs::directory_iterator(dir / "run" / "recordings")) {
    if (!e.is_directory()) continue;
    ++recordings;
    const YAML::Node meta = load_yaml_file(e.path() / "meta.yaml");
    const int frames = meta["frames"].as<int>();
    CHECK(frames > 100);
    CHECK(files_in(e.path() / "color") == frames);
    CHECK(files_in(e.path() / "depth") == frames);
  }
  CHECK(recordings == 3);

  // Learned from the extracted poses, not from the ground truth the renderer
  // also wrote: the conditions differ from those learned from poses.csv of the
  // same recordings, by what extraction leaves (well within a few cm).
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session truth(load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", registry.get()),
                *registry, quiet);
  std::vector<fs::path> recs;
  for (const auto& e : fs::directory_iterator(dir / "run" / "recordings"))
    if (e.is_directory()) recs.push_back(e.path());
  std::sort(recs.begin(), recs.end());
  const LearnedModel from_truth = truth.learn(truth.prepare_all(recs));
  const LearnedModel from_frames = load_model(dir / "run" / "model", truth.pipeline());
  const auto a = ranges(from_frames), b = ranges(from_truth);
  int compared = 0, differ = 0;
  for (const auto& [key, r] : a) {
    const auto it = b.find(key);
    if (it == b.end()) continue;
    ++compared;
    differ += !(r == it->second);
    INFO(key << ": frames [" << r.lo << ", " << r.hi << "], truth [" << it->second.lo << ", "
             << it->second.hi << "]");
    CHECK(std::abs(r.lo - it->second.lo) < 0.05);
    CHECK(std::abs(r.hi - it->second.hi) < 0.05);
  }
  CHECK(compared >= 24);
  CHECK(differ > compared / 2);

  // The pipeline's teacher refines the same model from another start; the
  // tree then ends in SUCCESS, not only the ground truth.
  const auto taught = test::run_cli("--json execute " + rgbd + " --model " +
                                    (dir / "run" / "model").string() + " --seed 11");
  INFO(taught.err);
  REQUIRE(taught.exit_code == 0);
  const auto t = nlohmann::json::parse(taught.out);
  INFO(t.dump());
  CHECK(t["execution"]["success"] == true);
  CHECK(t["execution"]["tree_status"] == "SUCCESS");
}
