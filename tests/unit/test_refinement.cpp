// Interactive refinement (paper §3.3, Alg. 3, Table 4): the four failure
// scenarios of the trash pipeline end with the trash in the can thanks to the
// simulated teacher, a second run needs fewer changes, the lid extension
// grows the tree only at the failed condition, and a kill -9 loses nothing
// confirmed.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "ilbert/bt_export.hpp"
#include "ilbert/refinement.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

struct Rig : test::TrashSession {
  using TrashSession::TrashSession;
  /// Three demonstrations of one careful participant, learned into `dir`/model.
  void learn(const fs::path& dir, std::uint64_t seed) {
    save_model(TrashSession::learn(dir / "recordings", seed), dir / "model");
  }

  RefinementReport refine(const fs::path& model, const std::string& scenario, std::uint64_t seed) {
    ModelStore store = ModelStore::open(model, session.pipeline());
    auto teacher = session.make_teacher("", scenario);
    Refiner refiner(session, store, *teacher);
    ExecuteOptions eo;
    eo.scenario = scenario;
    eo.seed = seed;
    return refiner.execute(eo);
  }
};

std::string signature(const BehaviorTree& t, NodeId id) {
  const BtNode& n = t.node(id);
  std::string s = std::string(node_kind_name(n.kind)) + ":" + n.name;
  if (n.kind == NodeKind::RangeCondition) s += "(" + n.feature + ")";
  if (n.kind == NodeKind::Action) s = "A:" + n.action_name;
  if (!n.children.empty()) {
    s += "[";
    for (NodeId c : n.children) s += signature(t, c) + ",";
    s += "]";
  }
  return s;
}

/// Every named node's subtree as text (kinds, names, features, actions).
std::map<std::string, std::string> signatures(const BehaviorTree& t) {
  std::map<std::string, std::string> out;
  for (NodeId id : t.preorder())
    if (!t.node(id).name.empty() && t.node(id).name != "root")
      out[t.node(id).name] = signature(t, id);
  return out;
}

}  // namespace

TEST_CASE("Alg. 3 widens a range to the current value plus epsilon", "[refinement]") {
  Range r{0.2, 0.4};
  CHECK(adapt_range(r, 0.5, 0.1));
  CHECK(r.lo == 0.2);
  CHECK(r.hi == Approx(0.55));  // (1 + eps) * v
  CHECK(adapt_range(r, 0.1, 0.1));
  CHECK(r.lo == Approx(0.09));  // (1 - eps) * v
  CHECK_FALSE(adapt_range(r, 0.3, 0.1));
  Range neg{-0.05, -0.04};
  CHECK(adapt_range(neg, -0.08, 0.1));
  CHECK(neg.lo == Approx(-0.088));  // mirrored: the value is inside afterwards
  CHECK(neg.contains(-0.08));
  CHECK_FALSE(adapt_range(neg, std::nan(""), 0.1));
  // The margin stays inside the feature's domain: containment is 0 or 1.
  Range held{0.0, 0.5};
  CHECK(adapt_range(held, 1.0, 0.1, Range{0.0, 1.0}));
  CHECK(held.hi == 1.0);
  Range z{-0.2, -0.1};  // distance_z: unbounded, the margin as before
  CHECK(adapt_range(z, 0.1, 0.1, Range{}));
  CHECK(z.hi == Approx(0.11));
}

TEST_CASE("every scenario ends with the trash in the can with the simulated teacher's help",
          "[refinement][slow]") {
  Rig rig;
  test::TempDir dir("study");
  for (const std::string scenario :
       {"trash_outside_area", "pregrasp_above", "release_height", "lid_on_can"}) {
    StudyOptions so;
    so.scenario = scenario;
    so.seeds = 20;
    so.work_dir = dir / scenario;
    const StudyResult r = run_refinement_study(rig.session, so);
    int helped = 0;
    for (const auto& run : r.first) {
      INFO(scenario << " seed " << run.seed << ": " << run.failure);
      CHECK(run.success);
      helped += run.questions > 0;
    }
    // The refined model, a new start state drawn the same way.
    for (const auto& run : r.second) {
      INFO(scenario << " second run, seed " << run.seed << ": " << run.failure);
      CHECK(run.success);
    }
    const int first = r.first_table.pre_total + r.first_table.post_total;
    const int second = r.second_table.pre_total + r.second_table.post_total;
    INFO(scenario << ": first run " << first << " changes, second run " << second);
    CHECK(r.successes(r.first) == 20);
    CHECK(helped == 20);  // the scenario really needs the teacher
    if (scenario == "lid_on_can") {
      // Each run draws a new trash position, and the grown lid actions hold
      // dis_hand_trash in their pre-conditions (the paper's F_pre = F, which
      // this pipeline keeps): one widening per new position is irreducible,
      // in the second run as in the first (measured: 21 of 22 changes in
      // each, docs/refinement.md). Learning must not make it worse.
      CHECK(second <= first);
    } else {
      CHECK(second < first);
    }
    // Table 4's layout sums to its totals.
    // Followed widenings are pre-condition changes: their own column, in the totals.
    // So are the adjacency step's (propagated), pre and post rows.
    auto sum = [](const ChangeTable::Cells& cells) {
      int n = 0;
      for (const auto& [action, features] : cells)
        for (const auto& [feature, k] : features) n += k;
      return n;
    };
    const int pre = sum(r.first_table.pre), post = sum(r.first_table.post);
    const int followed = sum(r.first_table.followed);
    const int propagated = sum(r.first_table.propagated),
              propagated_post = sum(r.first_table.propagated_post);
    CHECK(pre + followed + propagated == r.first_table.pre_total);
    CHECK(post + propagated_post == r.first_table.post_total);
    CHECK(followed == r.first_table.followed_total);
    CHECK(propagated + propagated_post == r.first_table.propagated_total);
    int followed_runs = 0;
    for (const auto& run : r.first) followed_runs += run.followed;
    CHECK(followed_runs == followed);
  }
}

TEST_CASE("the pre-grasp scenario produces the failure its description names", "[refinement]") {
  Rig rig;
  test::TempDir dir("pregrasp");
  StudyOptions so;
  so.scenario = "pregrasp_above";
  so.seeds = 4;
  so.work_dir = dir.path();
  const StudyResult r = run_refinement_study(rig.session, so);
  CHECK(r.successes(r.first) == so.seeds);
  // Move-to-Trash's post-condition on dis_hand_trash, once per user...
  CHECK(r.first_table.post.at("move_to_trash").at("dis_hand_trash") == so.seeds);
  // ...and never the paper's pre-condition failure on that feature.
  const auto pre = r.first_table.pre.find("move_to_trash");
  CHECK((pre == r.first_table.pre.end() || pre->second.count("dis_hand_trash") == 0));
  const ScenarioSpec* s = rig.session.pipeline().scenario("pregrasp_above");
  REQUIRE(s);
  CHECK(s->description.find("post-condition on dis_hand_trash fails") != std::string::npos);
}

TEST_CASE("without a teacher the deviation scenarios fail where the paper says", "[refinement]") {
  Rig rig;
  test::TempDir dir("noteacher");
  rig.learn(dir.path(), 3);
  LearnedModel m = load_model(dir / "model", rig.session.pipeline());
  for (const std::string scenario : {"trash_outside_area", "pregrasp_above", "lid_on_can"}) {
    ExecuteOptions eo;
    eo.scenario = scenario;
    eo.seed = 3;
    ExecutionReport r = rig.session.execute(m, eo);
    INFO(scenario << ": " << r.failure);
    CHECK_FALSE(r.success);
    CHECK(r.failure.find("pre-condition") != std::string::npos);
  }
}

TEST_CASE("the lid extension grows a subtree at the failed condition and keeps the rest",
          "[refinement]") {
  Rig rig;
  test::TempDir dir("lid");
  rig.learn(dir.path(), 5);
  const LearnedModel before = load_model(dir / "model", rig.session.pipeline());
  RefinementReport r = rig.refine(dir / "model", "lid_on_can", 5);
  REQUIRE(r.execution.success);
  const RefinementRecord* grow = nullptr;
  for (const auto& rec : r.records)
    if (rec.failure == "unseen_state" && rec.resolution == "grow") grow = &rec;
  REQUIRE(grow);
  CHECK(grow->failed_feature == "dis_xy_trashcan_lid");
  std::set<std::string> added;
  for (const auto& a : grow->added_actions) added.insert(a.name);
  CHECK(added ==
        std::set<std::string>{"move_to_lid", "grasp_lid", "move_to_drop_off", "release_lid"});

  ModelStore store = ModelStore::open(dir / "model", rig.session.pipeline());
  const BehaviorTree& after = store.model().tree;
  // Node for node: every guard and every post-condition check of the learned
  // tree is still there with the same nodes (kinds, features, actions; the
  // ranges may have been widened); the lid actions hang in front of the
  // guard whose condition failed.
  std::map<std::string, std::string> was = signatures(before.tree), now = signatures(after);
  for (const auto& [name, sig] : was) {
    const bool guard_or_post = name.size() > 4 && (name.substr(name.size() - 4) == "_pre" ||
                                                   name.substr(name.size() - 5) == "_done");
    INFO(name);
    REQUIRE(now.count(name));
    if (guard_or_post)
      CHECK(now[name] == sig);  // Fallbacks above the failed guard gained the achievers
  }
  CHECK(now["move_to_trash_pre"] == was["move_to_trash_pre"]);
  const std::string grown = now["move_to_trash"];
  for (const char* a : {"move_to_lid", "grasp_lid", "move_to_drop_off", "release_lid"})
    CHECK(grown.find(std::string("A:") + a) != std::string::npos);
}

TEST_CASE("history replays onto a model folder left one step behind, and undo reverts",
          "[refinement]") {
  Rig rig;
  test::TempDir dir("replay");
  rig.learn(dir.path(), 2);
  fs::copy(dir / "model", dir / "learned", fs::copy_options::recursive);
  RefinementReport r = rig.refine(dir / "model", "trash_outside_area", 2);
  REQUIRE(r.records.size() >= 1);
  ModelStore full = ModelStore::open(dir / "model", rig.session.pipeline());
  // A crash after the history line but before the model files: the learned
  // files with the whole history beside them.
  fs::copy_file(dir / "model/history.jsonl", dir / "learned/history.jsonl");
  ModelStore replayed = ModelStore::open(dir / "learned", rig.session.pipeline());
  CHECK(replayed.model().revision == full.model().revision);
  CHECK(replayed.model().model.actions == full.model().model.actions);
  CHECK(replayed.model().tree.same_shape(full.model().tree));
  // Undo the last change: its ranges go back.
  const RefinementRecord last = full.history().back();
  REQUIRE(full.undo_last());
  ModelStore undone = ModelStore::open(dir / "model", rig.session.pipeline());
  CHECK(undone.history().back().failure == "undo");
  CHECK(undone.history().back().undoes == last.revision);
  for (const auto& c : last.changes) {
    const ActionModel* a = undone.model().model.find_action(c.action);
    if (!a || c.side == "goal") continue;
    const int f = undone.model().model.action_index(c.action) >= 0
                      ? static_cast<int>(std::find(undone.model().model.features.begin(),
                                                   undone.model().model.features.end(), c.feature) -
                                         undone.model().model.features.begin())
                      : -1;
    const Condition* cond = find_condition(c.side == "pre" ? a->pre : a->post, f);
    REQUIRE(cond);
    CHECK(cond->range == c.before);
  }
}

TEST_CASE("kill -9 during refinement never loses a confirmed change nor leaves a half-written file",
          "[refinement][crash]") {
  Rig rig;
  test::TempDir dir("crash");
  rig.learn(dir.path(), 4);
  fs::copy(dir / "model", dir / "learned", fs::copy_options::recursive);
  // Killed at chosen points (ILBERT_KILL_AT, framework/src/core/fault.hpp), not
  // after a delay: the kills land mid-refinement on a build of any speed.
  int killed_with_history = 0, killed = 0;
  for (const char* point : {"append:1", "commit:1", "atomic-write:1", "atomic-write:6", "append:2",
                            "commit:2", "atomic-write:12", "atomic-write:20"}) {
    INFO(point);
    fs::remove_all(dir / "model");
    fs::copy(dir / "learned", dir / "model", fs::copy_options::recursive);
    const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
    const std::string model = (dir / "model").string();
    pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      ::setenv("ILBERT_KILL_AT", point, 1);
      int null = ::open("/dev/null", O_WRONLY);
      dup2(null, 1);
      dup2(null, 2);
      execl(ILBERT_CLI, ILBERT_CLI, "-q", "execute", pipeline.c_str(), "--model", model.c_str(),
            "--scenario", "lid_on_can", "--seed", "4", static_cast<char*>(nullptr));
      _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    const bool was_killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    const std::string name(point);
    if (name.substr(name.size() - 2) == ":1") CHECK(was_killed);  // every run gets that far
    killed += was_killed ? 1 : 0;
    // The folder loads, and holds every change whose history line was written.
    ModelStore after = ModelStore::open(dir / "model", rig.session.pipeline());
    LearnedModel expected = load_model(dir / "learned", rig.session.pipeline());
    for (const auto& rec : after.history()) apply_record(expected, rec);
    CHECK(after.model().revision == static_cast<long>(after.history().size()));
    CHECK(after.model().model.actions == expected.model.actions);
    CHECK(after.model().tree.same_shape(expected.tree));
    killed_with_history += !after.history().empty();
    // The next change lands on a clean line (a record torn by the kill was
    // cut off), and the folder opens with it.
    if (!after.history().empty()) {
      const std::size_t n = after.history().size();
      CHECK(after.undo_last());
      CHECK(ModelStore::open(dir / "model", rig.session.pipeline()).history().size() == n + 1);
    }
  }
  CHECK(killed >= 5);
  CHECK(killed_with_history > 0);  // some kills did land mid-refinement
}

TEST_CASE("the terminal teacher drives the lid scenario to success from a scripted stdin",
          "[refinement][terminal]") {
  Rig rig;
  test::TempDir dir("terminal");
  rig.learn(dir.path(), 6);
  fs::copy(dir / "model", dir / "for_terminal", fs::copy_options::recursive);
  // The answers a person would give, taken from the simulated user on the
  // same model and start state: y/n, an action's name, 0 for "none of these",
  // and the demonstration of the lid actions the demo source performs (the
  // first from here, the others with the scene reset but for the lid on the can).
  RefinementReport sim = rig.refine(dir / "model", "lid_on_can", 6);
  REQUIRE(sim.execution.success);
  std::string script;
  std::vector<std::pair<std::string, std::string>> dialogue;
  for (const auto& rec : sim.records)
    dialogue.insert(dialogue.end(), rec.dialogue.begin(), rec.dialogue.end());
  dialogue.insert(dialogue.end(), sim.unresolved.begin(), sim.unresolved.end());
  for (const auto& [question, answer] : dialogue) {
    if (answer == "yes")
      script += "y\n";
    else if (answer == "no")
      script += "n\n";
    else if (answer == "(none of these)")
      script += "0\n";
    else if (answer == "0 demonstrations")
      script += "none\n";
    else if (answer.find("demonstrations") != std::string::npos)
      script +=
          "synthesize move_to_lid grasp_lid move_to_drop_off release_lid move_to_trash keep lid "
          "trashcan\n";
    else
      script += answer + "\n";
  }
  test::write_text(dir / "answers.txt", script);
  const std::string cmd = std::string(ILBERT_CLI) + " -q --json execute " +
                          (test::source_dir() / "pipelines/trash_disposal.yaml").string() +
                          " --model " + (dir / "for_terminal").string() +
                          " --scenario lid_on_can --seed 6 --teacher terminal_teacher < " +
                          (dir / "answers.txt").string() + " > " + (dir / "out.json").string() +
                          " 2> " + (dir / "dialogue.txt").string();
  const int rc = std::system(cmd.c_str());
  std::ifstream out(dir / "out.json");
  std::stringstream text;
  text << out.rdbuf();
  INFO(text.str());
  CHECK(WEXITSTATUS(rc) == 0);
  auto j = nlohmann::json::parse(text.str());
  CHECK(j["ok"] == true);
  CHECK(j["refinements"].get<int>() == static_cast<int>(sim.records.size()));
  // The dialogue showed the action list with an info line for each action.
  std::ifstream shown(dir / "dialogue.txt");
  std::stringstream d;
  d << shown.rdbuf();
  CHECK(d.str().find("move_to_trash  - Move the open gripper to the trash") != std::string::npos);
}

TEST_CASE("eval refinement reports first and second runs in Table 4's layout",
          "[refinement][cli]") {
  test::TempDir dir("eval-refinement");
  // On the trash pipeline's earlier learner settings, whose Move-to-Trash
  // has a pre-condition on the trash's place (support/trash_session.hpp).
  const std::string pipeline = test::trash_pipeline_earlier_learner().string();
  const auto r =
      test::run_cli("--json eval refinement " + pipeline +
                    " --scenario trash_outside_area --seeds 3 --work " + (dir / "work").string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  REQUIRE(j["scenarios"].size() == 1);
  const auto& s = j["scenarios"][0];
  CHECK(s["scenario"] == "trash_outside_area");
  CHECK(s["first"]["success"] == 3);
  CHECK(s["first"]["runs"].size() == 3);
  // The trash beyond the demonstrated area: Move-to-Trash's pre-condition
  // on dis_xy_trash_trashcan is widened once per user in the first run.
  CHECK(s["first"]["changes"]["pre"]["move_to_trash"]["dis_xy_trash_trashcan"] == 3);
  CHECK(s["second"]["mean_pre"].get<double>() < s["first"]["mean_pre"].get<double>());
  // Widenings along a confirmed motion are counted: their own column, in the totals.
  int followed = 0;
  for (const auto& run : s["first"]["runs"]) followed += run["followed"].get<int>();
  CHECK(followed > 0);  // the hand passing the lid farther out than shown
  CHECK(s["first"]["changes"]["followed_total"] == followed);
  CHECK(s["first"]["changes"]["pre_total"].get<int>() >=
        followed +
            s["first"]["changes"]["pre"]["move_to_trash"]["dis_xy_trash_trashcan"].get<int>());
  CHECK(fs::exists(dir / "work" / "trash_outside_area" / "seed_1" / "model" / "history.jsonl"));
  // The careful users of the shipped pipeline never slip; every run says so.
  for (const auto& run : s["first"]["runs"]) {
    CHECK(run["questions"].get<int>() > 0);
    CHECK(run["info_requests"] == 0);
    CHECK(run["contradictions"] == 0);
    CHECK(run["undone"] == 0);
  }

  const auto bad = test::run_cli("eval refinement " + pipeline + " --scenario no_such --seeds 1");
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("'no_such' is not a scenario") != std::string::npos);

  // The study's users can be wrong: their slips are counted per run.
  const auto users = test::run_cli(
      "--json eval refinement " + pipeline +
      " --scenario trash_outside_area --seeds 1 --study-users --work " + (dir / "users").string());
  INFO(users.err);
  REQUIRE(users.exit_code <= 1);
  const auto u = nlohmann::json::parse(users.out)["scenarios"][0];
  CHECK(u["first"]["runs"][0]["info_requests"].get<int>() > 0);  // seed 1 asks what actions do
  const auto none =
      test::run_cli("eval refinement " +
                    (test::source_dir() / "pipelines/trash_disposal_classifier.yaml").string() +
                    " --study-users --seeds 1 --work " + (dir / "none").string());
  CHECK(none.exit_code == 2);
  CHECK(none.err.find("no `study:` block") != std::string::npos);
  // A study block without an error model: refused, not careful users.
  std::ifstream in(pipeline);
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string from = "  teacher_params:\n";
  REQUIRE(yaml.find(from) != std::string::npos);
  yaml.erase(yaml.find(from), yaml.find("  reactivity:", yaml.find(from)) - yaml.find(from));
  const fs::path copy = test::source_dir() / "pipelines" / "worlds";
  test::write_text(dir / "pipelines" / "no_users.yaml", yaml);
  fs::copy(copy, dir / "pipelines" / "worlds", fs::copy_options::recursive);
  const auto no_users =
      test::run_cli("eval refinement " + (dir / "pipelines" / "no_users.yaml").string() +
                    " --study-users --seeds 1 --work " + (dir / "nu").string());
  CHECK(no_users.exit_code == 2);
  CHECK(no_users.err.find("no_users.yaml:") != std::string::npos);
  CHECK(no_users.err.find("the study block has no teacher_params") != std::string::npos);
}

TEST_CASE("a confused simulated user mixes up Move-to-Trash and Move-to-Trashcan (§4.3.3)",
          "[refinement]") {
  test::TempDir dir("confused");
  // The trash pipeline with the teacher's confusion_rate at 1.
  std::ifstream in(test::source_dir() / "pipelines/trash_disposal.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string world = "world: worlds/";
  const std::string expert = "      expert:\n";
  REQUIRE(yaml.find(world) != std::string::npos);
  REQUIRE(yaml.find(expert) != std::string::npos);
  yaml.replace(yaml.find(world), world.size(),
               "world: " + (test::source_dir() / "pipelines/worlds").string() + "/");
  yaml.replace(yaml.find(expert), expert.size(), "      confusion_rate: 1.0\n" + expert);
  test::write_text(dir / "confused.yaml", yaml);

  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(load_pipeline(dir / "confused.yaml", registry.get()), *registry, quiet);
  Rig rig;
  rig.learn(dir.path(), 1);
  const LearnedModel before = load_model(dir / "model", session.pipeline());

  ModelStore store = ModelStore::open(dir / "model", session.pipeline());
  auto teacher = session.make_teacher("", "trash_outside_area");
  Refiner refiner(session, store, *teacher);
  ExecuteOptions eo;
  eo.scenario = "trash_outside_area";
  eo.seed = 1;
  const RefinementReport r = refiner.execute(eo);
  REQUIRE_FALSE(r.records.empty());
  // The right answer is "yes, Move-to-Trash" (the careful user of the other
  // tests); the confused one takes it for Move-to-Trashcan.
  const auto& d = r.records.front().dialogue;
  REQUIRE(d.size() >= 2);
  CHECK(d[0].second == "no");
  CHECK(d[1].second == "move_to_trashcan");

  // Undo takes every confused change back, newest first.
  ModelStore again = ModelStore::open(dir / "model", session.pipeline());
  while (again.undo_last()) {
  }
  const LearnedModel restored = load_model(dir / "model", session.pipeline());
  for (const auto& a : before.model.actions) {
    const ActionModel* now = restored.model.find_action(a.name);
    REQUIRE(now);
    for (const auto& c : a.pre) CHECK(find_condition(now->pre, c.feature)->range == c.range);
    for (const auto& c : a.post) CHECK(find_condition(now->post, c.feature)->range == c.range);
  }
}

TEST_CASE("a guard admits its action's post range and an overshoot of it by Alg. 3's margin",
          "[refinement]") {
  ActionModel release;
  release.name = "release";
  // The hand's distance to the block grows from holding it to letting go.
  release.pre = {Condition{0, Range{0.08, 0.10}}, Condition{1, Range{0.0, 1.0}}};
  release.post = {Condition{0, Range{0.11, 0.13}}};
  const Range up = guard_range(release, release.pre[0]);
  CHECK(up.lo == Approx(0.08));
  CHECK(up.hi == Approx(0.143));  // 0.13 + 0.1 * 0.13
  // A feature without a post-condition: the pre range alone.
  CHECK(guard_range(release, release.pre[1]) == Range{0.0, 1.0});
  // Decreasing towards the post (a reach): the overshoot is below it, at
  // most the post range's width.
  ActionModel reach;
  reach.pre = {Condition{0, Range{0.2, 0.5}}};
  reach.post = {Condition{0, Range{0.08, 0.081}}};
  const Range g = guard_range(reach, reach.pre[0]);
  CHECK(g.lo == Approx(0.079));
  CHECK(g.hi == Approx(0.5));
  // Overlapping ranges: the post's far side reaches out the same way.
  reach.post = {Condition{0, Range{0.15, 0.25}}};
  const Range o = guard_range(reach, reach.pre[0]);
  CHECK(o.lo == Approx(0.135));
  CHECK(o.hi == Approx(0.5));
  // Never below 0 from ranges of a distance.
  reach.post = {Condition{0, Range{0.0, 0.05}}};
  CHECK(guard_range(reach, reach.pre[0]).lo == 0.0);
  // A post range inside the pre range: the pre range.
  reach.post = {Condition{0, Range{0.3, 0.4}}};
  CHECK(guard_range(reach, reach.pre[0]) == Range{0.2, 0.5});
}

TEST_CASE("after a change the tree's guards are the planner's guard_range, not the bare pre",
          "[refinement]") {
  Rig rig;
  test::TempDir dir("guards");
  rig.learn(dir.path(), 2);
  LearnedModel m = load_model(dir / "model", rig.session.pipeline());
  ActionModel& a = *m.model.find_action("move_to_trash");
  // Widen a pre range the action changes: the guard must stay the hull with the post.
  REQUIRE_FALSE(a.post.empty());
  const Condition* post = &a.post.front();
  for (auto& c : a.pre)
    if (c.feature == post->feature) c.range.hi += 0.05;
  sync_tree_ranges(m.tree, m.model);
  const auto contexts = classify_conditions(m.tree);
  int guards = 0;
  for (NodeId id : m.tree.preorder()) {
    const BtNode& n = m.tree.node(id);
    if (n.kind != NodeKind::RangeCondition || contexts[id].role != ConditionRole::Pre) continue;
    const ActionModel& owner = m.model.actions[contexts[id].action];
    const Condition* pre = find_condition(owner.pre, n.condition.feature);
    REQUIRE(pre);
    CHECK(n.condition.range == guard_range(owner, *pre));
    guards += find_condition(owner.post, n.condition.feature) != nullptr;
  }
  CHECK(guards > 0);  // some guards really are hulls with a post range
}

TEST_CASE("'the task is done' adapts the goal; a confirmed action's guard follows its motion",
          "[refinement]") {
  Rig rig;
  int done = 0, succeeded = 0, followed = 0, seeds = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    test::TempDir dir("done");
    rig.learn(dir.path(), seed);
    // The trash dropped from higher up lies deeper than in any demonstration.
    const RefinementReport high = rig.refine(dir / "model", "release_height", seed);
    CHECK(high.execution.success);
    CHECK(high.execution.status == Status::Success);  // the tree, not only the ground truth
    bool ended_done = false, ended_succeeded = false;
    for (const auto& r : high.records) {
      ended_done = ended_done || r.resolution == "adapt_goal";
      ended_succeeded = ended_succeeded || r.resolution == "adapt_post";
    }
    done += ended_done;
    succeeded += !ended_done && ended_succeeded;

    test::TempDir far("follow");
    rig.learn(far.path(), seed);
    const RefinementReport out = rig.refine(far / "model", "trash_outside_area", seed);
    CHECK(out.execution.success);
    followed += out.followed;
    for (const auto& r : out.records) {
      if (r.resolution != "follow_confirmed") continue;
      CHECK(r.dialogue.empty());  // no question asked
      REQUIRE_FALSE(r.changes.empty());
      CHECK(r.changes.front().side == "pre");
      CHECK(r.changes.front().action == r.action);
    }
    ++seeds;
  }
  // Every release_height run ended by "the task is done" or, before the
  // goal was asked about, by "yes, the release succeeded" (which fixes the
  // release's post-condition, and the goal then holds): most by the first.
  CHECK(done + succeeded == seeds);
  CHECK(done >= seeds / 2);
  CHECK(followed >= 2);  // the hand passing the lid on the way out was followed
}

TEST_CASE("a check widened where the robot's motion was heading gets no margin on that side",
          "[refinement]") {
  // release_height, seed 10: "is Move-to-Trashcan right? no, Release-Trash"
  // while the trash, carried towards the opening, rises above the shown
  // height. The horizontal distance was closing in (the user said "release
  // now" there, not before): widened to the value itself. The height was
  // moving away from the range: Alg. 3's margin beyond it.
  // The earlier learner settings' tree (support/trash_session.hpp).
  Rig rig(test::trash_pipeline_earlier_learner());
  test::TempDir dir("approach");
  rig.learn(dir.path(), 10);
  const RefinementReport r = rig.refine(dir / "model", "release_height", 10);
  CHECK(r.execution.success);
  int approached = 0, away = 0;
  for (const auto& rec : r.records) {
    if (rec.resolution != "backtrack_post") continue;
    for (const auto& c : rec.changes) {
      if (c.action != "move_to_trashcan" || c.side != "post") continue;
      const auto at = std::find(rec.feature_names.begin(), rec.feature_names.end(), c.feature);
      REQUIRE(at != rec.feature_names.end());
      const double v = rec.feature_values[at - rec.feature_names.begin()];
      if (c.feature == "dis_xy_trash_trashcan") {
        CHECK(c.after.hi == Approx(v));
        ++approached;
      }
      if (c.feature == "dis_z_trash_trashcan") {
        CHECK(c.after.hi == Approx(v * 1.1));
        ++away;
      }
    }
  }
  CHECK(approached >= 1);
  CHECK(away >= 1);
}
