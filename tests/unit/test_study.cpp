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

// Three participants and Table 2; two of the eight classifiers (the study's
// and the fastest) keep the test short.
const std::string kSmall = " --participants 3 --extended --seed 5 --models decision_tree";

/// The trash pipeline with Table 2's two groups cut to one participant with
/// one demonstration each (the lid group keeps its start), once per process.
std::string small_pipeline() {
  static test::TempDir dir("study-pipeline");
  static const std::string path = [] {
    std::string yaml = test::read_text(trash_pipeline());
    const auto replace = [&](const std::string& what, const std::string& with) {
      const auto at = yaml.find(what);
      REQUIRE(at != std::string::npos);
      yaml.replace(at, what.size(), with);
    };
    replace("world: worlds/", "world: " + (test::source_dir() / "pipelines/worlds").string() + "/");
    for (const char* n : {"10", "11"})
      replace(std::string("      participants: ") + n + "\n      demos_per_participant: 2",
              "      participants: 1\n      demos_per_participant: 1");
    const fs::path file = dir / "trash_disposal.yaml";
    test::write_text(file, yaml);
    return file.string();
  }();
  return path;
}

/// The full run, once per test binary run.
const fs::path& full_run() {
  static test::TempDir dir("study-full");
  static const bool made = [] {
    const auto r = test::run_cli("--json eval study " + small_pipeline() + kSmall + " --out " +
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
  const StudyResults r = parse_study_results(test::read_text(out / "results.json"), "results.json");
  REQUIRE(r.rows.size() == 3);
  CHECK(r.models == std::vector<std::string>{"decision_tree", "svm_poly3"});
  // Table 1: 2 models x 3 folds; Table 2: 2 models x 5 folds (a participant
  // of each of study.extended's groups).
  CHECK(r.folds.size() == 2 * 3 + 2 * 5);
  CHECK(r.extended_participants == 2);
  REQUIRE(r.extended_groups.size() == 2);
  CHECK(r.extended_groups[1].rfind("1 x 1: the lid on the can at the start", 0) == 0);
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
    // The paper's protocol: the own tree runs whenever it is built.
    CHECK((p.model_used == "classifier") == p.bt_classifier_built);
    if (p.bt_classifier_built) CHECK(p.bt_classifier_lenient);
    if (p.bt_true) CHECK(p.bt_true_lenient);
    CHECK(p.demos_exact_argmax <= p.demos);
    CHECK(p.demos_exact_decoded <= p.demos);
    // Every change of a run is in its total.
    CHECK(p.first.total() == p.first.table.total());
    CHECK(p.first.retries == p.first.table.retries_total);
    CHECK(p.first.propagated == p.first.table.propagated_total);
    bt_classifier_built += p.bt_classifier_built;
    CHECK(p.bt_true == p.bt_true_reason.empty());
    bt_true += p.bt_true;
    bt_classifier += p.bt_classifier;
  }
  for (const auto& f : r.folds) {
    CHECK(f.test.f1 > 0.3);
    CHECK(f.test.f1 <= 1.0);
    CHECK(f.demos == (f.participant < 3 ? 3 : 1));
  }
  const std::string md = test::read_text(out / "results.md");
  for (const char* section :
       {"## The project's aims", "## Figure 7A", "## Table 1", "## Table 2", "## Table 4",
        "## Figure 10", "## Figure 11", "| BT built from true labels | "})
    CHECK(md.find(section) != std::string::npos);
  CHECK(md.find("| BT built from true labels | " + std::to_string(bt_true) +
                "/3 | >= 3/3 | "
                "14/20 |") != std::string::npos);
  CHECK(md.find("| BT built from classifier labels | " + std::to_string(bt_classifier_built) +
                "/3 | >= 3/3 | 10/20 |") != std::string::npos);
  // Table 2 says what its cohort is: the base one and the --extended participants.
  CHECK(md.find("## Table 2: extended cohort (5 participants)\n\nThe base cohort and 2 more "
                "participants: 11 demonstrations (2 more than Table 1's 9), "
                "leave-one-participant-out over all 5") != std::string::npos);
  CHECK(md.find("- 1 x 1: the lid on the can at the start") != std::string::npos);
  // The report's command line runs again as written (--extended is a flag).
  CHECK(md.find(" --seed 5 --extended --models decision_tree,svm_poly3`") != std::string::npos);
  CHECK(md.find("Table 2 (extended cohort): not run") == std::string::npos);
  CHECK(md.find("the classifier's tree = the true labels' tree " + std::to_string(bt_classifier) +
                "/3") != std::string::npos);
  // The criteria are defined where they are reported, the lenient one labelled.
  CHECK(md.find("## Protocol") != std::string::npos);
  CHECK(md.find("holding an action node for every action of the task's action set "
                "(move_to_trash, grasp_trash, move_to_trashcan, release_trash)") !=
        std::string::npos);
  CHECK(md.find("*lenient*: every demonstrated action only") != std::string::npos);
  CHECK(md.find("sd 0.002 m on every position") != std::string::npos);
  CHECK(md.find("| task done in the first run with the participant's own tree | ") !=
        std::string::npos);
  CHECK(md.find("| second-run changes per participant, every kind (own trees) | ") !=
        std::string::npos);
  // Segmentation: the paper's per-frame figure first, the decoded one beside it.
  CHECK(md.find("| segmentation exact (all demonstrations), per frame (the paper's) | ") !=
        std::string::npos);
  CHECK(md.find("| pre-conditions (every kind) | ") != std::string::npos);
  CHECK(md.find("| retries | ") != std::string::npos);
  CHECK(md.find("| of pre and post, propagated | ") != std::string::npos);
  CHECK(md.find("| svm_poly3 | ") != std::string::npos);
  CHECK(md.find("0.856 |") != std::string::npos);  // the paper's F1 of svm_poly3 (Table 1)
  for (const char* svg : {"figure7a.svg", "table4.svg", "figure10.svg"}) {
    const std::string s = test::read_text(out / svg);
    CHECK(s.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0) == 0);
    CHECK(s.find("<rect") != std::string::npos);
    CHECK(s.find("paper") != std::string::npos);
  }
}

TEST_CASE("the study library runs the small cohort without the CLI, as eval study does",
          "[study]") {
  // ilbert/study.hpp alone: what a test, the web interface or another front
  // end calls. The same study as full_run's command line, so the figures
  // must be its own, byte for byte.
  test::TempDir dir("study-library");
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  const Pipeline pipeline = load_pipeline(small_pipeline(), registry.get());
  StudySpec spec = study_spec(pipeline, *registry);
  set_study_models(spec, {"decision_tree"}, *registry, "models");
  CHECK(spec.models == std::vector<std::string>{"decision_tree", "svm_poly3"});
  check_study_demonstrators(pipeline, *registry, spec, true);
  CohortOptions options;
  options.pipeline_arg = small_pipeline();
  options.participants = 3;
  options.extended = true;
  options.first_seed = options.last_seed = 5;
  Session session(pipeline, *registry, quiet);
  const std::vector<CohortRun> runs =
      run_cohort_studies(session, *registry, spec, options, dir / "out", quiet);
  REQUIRE(runs.size() == 1);
  const CohortRun& run = runs.front();
  CHECK(run.first == 0);
  CHECK(run.last == 3);
  CHECK(run.ext_jobs == 5);
  CHECK(run.train_seconds.count("svm_poly3") == 1);
  const StudyResults& r = run.results;
  REQUIRE(r.rows.size() == 3);
  CHECK(r.folds.size() == 2 * 3 + 2 * 5);
  for (const auto& f : r.folds) {
    CHECK(f.test.f1 > 0.3);
    CHECK(f.test.f1 <= 1.0);
  }
  int ran = 0;
  for (const auto& p : r.rows) {
    CHECK(p.demos == 3);
    CHECK(p.model_used != "none");
    ran += p.first.ran && p.second.ran;
  }
  CHECK(ran == 3);
  // What it wrote is what the CLI wrote for the same study.
  for (const char* file : {"results.json", "results.md", "figure7a.svg", "table4.svg"})
    CHECK(test::read_text(dir / "out" / file) == test::read_text(full_run() / file));
  CHECK(read_study_results(dir / "out").rows.size() == 3);
  // --force's check: a folder holding something else is refused.
  test::write_text(dir / "out" / "mine.txt", "x");
  CHECK_THROWS_AS(prepare_study_out(dir / "out", true), InputError);
}

TEST_CASE("eval study: shards 1/2 and 2/2 merge into the full run, byte for byte", "[study][cli]") {
  test::TempDir dir("study-shards");
  for (const char* shard : {"1/2", "2/2"}) {
    const auto r =
        test::run_cli("--json eval study " + small_pipeline() + kSmall + " --shard " + shard +
                      " --threads 1 --out " + (dir / (std::string("shard") + shard[0])).string());
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
  }
  const StudyResults one =
      parse_study_results(test::read_text(dir / "shard1" / "results.json"), "shard1/results.json");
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
    CHECK(test::read_text(dir / "merged" / file) == test::read_text(full_run() / file));
  }
}

TEST_CASE("eval study's users: the study's error model over the teacher's, its profile",
          "[study]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(load_pipeline(trash_pipeline(), registry.get()), *registry, quiet);
  const StudySpec spec = study_spec(session.pipeline(), *registry);
  // The participants' extra demonstrations are made like their first ones.
  CHECK(spec.teacher_params["profile"].as<std::string>() == spec.profile);
  CHECK(spec.profile == "humanlike");
  REQUIRE(spec.teacher_params["confusion_rate"].IsSequence());

  // The refined runs' teacher is given the study's params: a user who always
  // asks what an action does, against the pipeline's careful teacher.
  test::TempDir dir("study-users");
  DemoRequest req;
  req.out_dir = dir / "recordings";
  req.demos_per_participant = 3;
  req.seed = 2;
  save_model(session.learn(session.prepare_all(session.make_demos(req))), dir / "model");
  YAML::Node asks = YAML::Clone(spec.teacher_params);
  asks["info_rate"] = 1.0;
  asks["confusion_rate"] = 0.0;
  asks["wrong_success_rate"] = 0.0;
  asks["late_rate"] = 0.0;
  ChangeTable sum;
  RefinementReport careful, asking;
  fs::copy(dir / "model", dir / "model2", fs::copy_options::recursive);
  refined_run(session, dir / "model", "", "trash_outside_area", 2, 2, sum, &careful);
  const StudyRun run =
      refined_run(session, dir / "model2", "", "trash_outside_area", 2, 2, sum, &asking, asks);
  REQUIRE(careful.questions > 0);
  CHECK(careful.info_requests == 0);
  CHECK(asking.info_requests > 0);
  CHECK(run.info_requests == asking.info_requests);  // what eval refinement reports

  // The small cohort's report names the error model and counts the slips.
  const std::string md = test::read_text(full_run() / "results.md");
  CHECK(md.find("## The simulated users") != std::string::npos);
  CHECK(md.find("confusion_rate: [0, 0.3]") != std::string::npos);
  CHECK(md.find("profile: humanlike") != std::string::npos);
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
  r = test::run_cli("eval study " + trash_pipeline() + " --seeds 3..1 --out " +
                    (dir / "s").string());
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("--seeds '3..1'") != std::string::npos);
  r = test::run_cli("eval study " + trash_pipeline() + " --seeds 1..2 --shard 1/2 --out " +
                    (dir / "s").string());
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("--seeds runs whole studies") != std::string::npos);
  r = test::run_cli("eval study " + trash_pipeline() + " --models nope --out " +
                    (dir / "c").string());
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("model 'nope'") != std::string::npos);

  // A study block with an unknown key, a wrong teacher param, and one naming
  // a missing scenario.
  const std::string text = test::read_text(trash_pipeline());
  struct Edit {
    std::string from, to, expected;
  };
  const std::vector<Edit> edits = {
      {"  demos_per_participant: 3\n", "  demos_per_participant: 3\n  colour: red\n", "colour"},
      {"    notice_rate: [0, 1]\n", "    notice_rate: [0, 1]\n    confusion: 0.1\n",
       "study.teacher_params"},
      {"reactivity: {scenario: reactivity_drop", "reactivity: {scenario: no_such_scenario",
       "'no_such_scenario' is not a scenario"},
      {"\n  actions: [move_to_trash,", "\n  actions: [fly_away, move_to_trash,",
       "study.actions: 'fly_away' is not an action"},
      {"          pause_rate: 0\n", "          pause_rate: 0\n          wings: 2\n", "wings"},
      {"robot_observation_noise: 0.002", "robot_observation_noise: -1", "robot_observation_noise"},
      {"      participants: 10\n", "      participants: 10\n      colour: blue\n", "colour"},
      {"        participant_prefix: e\n", "        participant_prefix: e\n        wings: 3\n",
       "study.extended[0]"}};
  for (std::size_t k = 0; k < edits.size(); ++k) {
    const Edit& e = edits[k];
    std::string edited = text;
    REQUIRE(edited.find(e.from) != std::string::npos);
    edited.replace(edited.find(e.from), e.from.size(), e.to);
    const fs::path copy = dir / "pipelines" / ("study_edit_" + std::to_string(k) + ".yaml");
    fs::create_directories(copy.parent_path());
    fs::copy(test::source_dir() / "pipelines" / "worlds", dir / "pipelines" / "worlds",
             fs::copy_options::recursive | fs::copy_options::skip_existing);
    std::ofstream(copy) << edited;
    r = test::run_cli("eval study " + copy.string() +
                      " --participants 2 --models svm_poly3 --out " + (dir / "d").string());
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find(copy.filename().string() + ":") != std::string::npos);
    CHECK(r.err.find(e.expected) != std::string::npos);
  }
  // Table 2's groups need participant ids apart from the base cohort's.
  {
    std::string edited = text;
    const std::string from = "participant_prefix: e\n";
    REQUIRE(edited.find(from) != std::string::npos);
    edited.replace(edited.find(from), from.size(), "participant_prefix: p\n");
    const fs::path copy = dir / "pipelines" / "study_same_ids.yaml";
    std::ofstream(copy) << edited;
    r = test::run_cli("eval study " + copy.string() +
                      " --participants 2 --extended --models svm_poly3 --out " +
                      (dir / "e").string());
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("study_same_ids.yaml:") != std::string::npos);
    CHECK(r.err.find("participant id 'p01' is already one of the cohort's") != std::string::npos);
  }
  // --extended needs the block's groups.
  {
    std::string edited = text;
    const auto at = edited.find("  extended:\n");
    REQUIRE(at != std::string::npos);
    edited.erase(at, edited.find("  # Figure 10") - at);
    const fs::path copy = dir / "pipelines" / "study_no_groups.yaml";
    std::ofstream(copy) << edited;
    r = test::run_cli("eval study " + copy.string() +
                      " --participants 2 --extended --models svm_poly3 --out " +
                      (dir / "f").string());
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("--extended: the study block has no `extended:` groups") != std::string::npos);
  }
}

TEST_CASE("eval study --seeds: one study per seed, every figure's mean and range", "[study][cli]") {
  test::TempDir dir("study-seeds");
  const auto r = test::run_cli("--json eval study " + trash_pipeline() +
                               " --participants 2 --models svm_poly3 --seeds 5..6 --threads 1 "
                               "--out " +
                               (dir / "out").string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(nlohmann::json::parse(r.out)["seeds"] == 2);
  std::vector<StudyResults> runs;
  for (int seed : {5, 6}) {
    const fs::path d = dir / "out" / ("seed_" + std::to_string(seed));
    runs.push_back(parse_study_results(test::read_text(d / "results.json"), "results.json"));
    CHECK(runs.back().seed == static_cast<std::uint64_t>(seed));
    CHECK(fs::exists(d / "results.md"));
  }
  const std::string md = test::read_text(dir / "out" / "seeds.md");
  CHECK(md == study_seeds_markdown(runs));
  CHECK(md.find("## Over 2 seeds (5 to 6)") != std::string::npos);
  CHECK(md.find("| figure | seed 5 | seed 6 | mean | range |") != std::string::npos);
  CHECK(md.find("| BT built from classifier labels | ") != std::string::npos);
  CHECK(md.find("The aims on the means over the seeds") != std::string::npos);
  // --force replaces what --seeds wrote, and only that.
  const auto again = test::run_cli("eval study " + trash_pipeline() +
                                   " --participants 2 --models svm_poly3 --seeds 5..5 --threads 1 "
                                   "--force --out " +
                                   (dir / "out").string());
  INFO(again.err);
  CHECK(again.exit_code == 0);
  CHECK_FALSE(fs::exists(dir / "out" / "seed_6"));
}
