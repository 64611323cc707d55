// The rehearsal before planning (rehearsal.hpp, issue 24): the robot replays
// people's demonstrations with its own primitives and the conditions widen to
// its values; and the dialogue never repeats an exchange that changed nothing
// more than twice.
#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>

#include "ilbert/features.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/rehearsal.hpp"
#include "ilbert/world.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

// tower.yaml with `rehearse: false` beside the shipped world.
fs::path tower_without_rehearsal(const test::TempDir& dir) {
  const fs::path src = test::source_dir() / "pipelines";
  fs::create_directories(dir / "worlds");
  fs::copy_file(src / "worlds" / "tabletop_tower.yaml", dir / "worlds" / "tabletop_tower.yaml");
  std::string text = test::read_text(src / "tower.yaml");
  const std::string at = "execution:\n";
  const auto pos = text.find(at);
  REQUIRE(pos != std::string::npos);
  text.insert(pos + at.size(), "  rehearse: false\n");
  test::write_text(dir / "tower.yaml", text);
  return dir / "tower.yaml";
}

}  // namespace

TEST_CASE("an action shown again cuts the intended sequence back to its first showing",
          "[rehearsal]") {
  using V = std::vector<std::string>;
  CHECK(intended_sequence(V{"reach", "grasp", "carry"}) == V{"reach", "grasp", "carry"});
  // A missed grasp, shown anew: reach, grasp, reach, grasp, carry.
  CHECK(intended_sequence(V{"reach", "grasp", "reach", "grasp", "carry"}) ==
        V{"reach", "grasp", "carry"});
  CHECK(intended_sequence(V{"a", "b", "c", "b", "d"}) == V{"a", "b", "d"});
  CHECK(intended_sequence(V{}).empty());
}

TEST_CASE("learning from people's demonstrations adapts the ranges to the robot's primitives",
          "[rehearsal]") {
  test::TempDir dir("rehearsal");
  const fs::path tower = test::source_dir() / "pipelines" / "tower.yaml";
  const auto demos =
      test::run_cli("demos '" + tower.string() + "' --profile humanlike --seed 3 --out '" +
                    (dir / "demos").string() + "'");
  REQUIRE(demos.exit_code == 0);

  const auto with =
      test::run_cli("learn '" + tower.string() + "' --json --demos '" + (dir / "demos").string() +
                    "' --out '" + (dir / "with").string() + "'");
  INFO(with.out << with.err);
  REQUIRE(with.exit_code == 0);
  const auto j = nlohmann::json::parse(with.out);
  const auto& r = j["rehearsal"];
  CHECK(r["supported"] == true);
  CHECK(r["rehearsed"] == 3);
  REQUIRE(!r["adapted"].empty());
  bool open_gripper = false, grasp_from_robot = false;
  for (const auto& c : r["adapted"]) {
    INFO(c.dump());
    const std::string reason = c["why"];
    if (reason.rfind("learned from the robot's primitive", 0) == 0) {
      // A new post-condition: nothing before it, the robot's end inside it.
      CHECK(c["before"].is_null());
      CHECK(c["side"] == "post");
      const double v = c["robot_value"];
      CHECK(v >= double(c["after"][0]));
      CHECK(v <= double(c["after"][1]));
      // This participant opens only a little beyond block B: the closing is
      // lost in the fingers' jitter and the grasp learns nothing of it.
      if (c["action"] == "grasp_b" && c["feature"] == "dis_fingers") grasp_from_robot = true;
      continue;
    }
    const double blo = c["before"][0], bhi = c["before"][1];
    const double alo = c["after"][0], ahi = c["after"][1];
    const std::string why = c["why"];
    CHECK((alo != blo || ahi != bhi));
    if (why.find("ends where the robot's primitive ends") != std::string::npos) {
      // The only narrowing: a post-condition cut back to just past where the
      // robot's primitive ends, which it still holds.
      CHECK(c["side"] == "post");
      if (why == "ends where the robot's primitive ends") CHECK((alo >= blo && ahi <= bhi));
      const double v = c["robot_value"];
      CHECK(v >= alo);
      CHECK(v <= ahi);
      continue;
    }
    CHECK(alo <= blo);  // else only ever widened
    CHECK(ahi >= bhi);
    if (why == "the robot's value") {
      REQUIRE(!c["robot_value"].is_null());
      const double v = c["robot_value"];
      CHECK(v >= alo);
      CHECK(v <= ahi);
      CHECK((v < blo || v > bhi));  // the robot's value was outside before
      // The robot's open gripper reads 0.14, wider than this person's hand.
      if (c["feature"] == "dis_fingers" && std::abs(v - 0.14) < 1e-6) open_gripper = true;
    }
  }
  CHECK(open_gripper);
  CHECK(grasp_from_robot);
  // So the carry needs the hand closed: the robot's open gripper (0.14) does
  // not pass its pre-condition, and the planner puts the grasp before it.
  const auto finger_range = [](const fs::path& model, const std::string& action,
                               const std::string& side) -> std::optional<Range> {
    for (const auto& a : YAML::LoadFile((model / "conditions.yaml").string())["actions"])
      if (a["name"].as<std::string>() == action && a[side]["dis_fingers"])
        return Range{a[side]["dis_fingers"][0].as<double>(),
                     a[side]["dis_fingers"][1].as<double>()};
    return std::nullopt;
  };
  const auto carry = finger_range(dir / "with", "carry_b_onto_a", "pre");
  REQUIRE(carry);
  CHECK(!carry->contains(0.14));
  REQUIRE(finger_range(dir / "with", "grasp_b", "post"));

  // Without the rehearsal the same demonstrations leave the ranges at the
  // person's values.
  const fs::path plain = tower_without_rehearsal(dir);
  const auto without =
      test::run_cli("learn '" + plain.string() + "' --json --demos '" + (dir / "demos").string() +
                    "' --out '" + (dir / "without").string() + "'");
  INFO(without.out << without.err);
  REQUIRE(without.exit_code == 0);
  const auto k = nlohmann::json::parse(without.out);
  CHECK(k["rehearsal"]["adapted"].empty());
  CHECK(!finger_range(dir / "without", "grasp_b", "post"));
  CHECK(test::read_text(dir / "with" / "conditions.yaml") !=
        test::read_text(dir / "without" / "conditions.yaml"));
}

TEST_CASE("the dialogue never repeats an exchange that changed nothing more than twice",
          "[rehearsal][refinement]") {
  // Humanlike runs with the simulated teacher that answered one question the
  // same way 40 times before (a retry that changes nothing, a grow that adds
  // nothing): each exchange without a change of the ranges may come at most
  // twice before the engine escalates.
  const std::vector<std::pair<std::string, std::string>> runs{
      {"sort", "2"}, {"sort", "6"}, {"tower", "2"}, {"clear_table", "3"}};
  for (const auto& [task, seed] : runs) {
    test::TempDir dir("repeats");
    const fs::path file = test::source_dir() / "pipelines" / (task + ".yaml");
    const auto r = test::run_cli("run '" + file.string() + "' --profile humanlike --json --seed " +
                                 seed + " --out '" + dir.path().string() + "'");
    INFO(task << " seed " << seed << ": " << r.out.substr(0, 400) << r.err.substr(0, 400));
    REQUIRE((r.exit_code == 0 || r.exit_code == 1));
    const fs::path history = dir / "model" / "history.jsonl";
    if (!fs::exists(history)) continue;
    std::map<std::string, int> repeats;
    std::istringstream lines(test::read_text(history));
    for (std::string line; std::getline(lines, line);) {
      const auto rec = nlohmann::json::parse(line);
      if (rec["resolution"] == "undo") continue;
      const bool changed = !rec["changes"].empty() ||
                           (rec.contains("added_actions") && !rec["added_actions"].empty());
      if (changed) {
        repeats.clear();
        continue;
      }
      std::string key = rec["failure"].get<std::string>() + "|" + rec["action"].get<std::string>() +
                        "|" + rec["failed_feature"].get<std::string>();
      for (const auto& qa : rec["dialogue"]) key += "|" + qa["answer"].get<std::string>();
      INFO(key);
      CHECK(++repeats[key] <= 2);
    }
  }
}

TEST_CASE("a cycle of an answer and its undo escalates and never gives up",
          "[rehearsal][refinement]") {
  // tower, humanlike seeds 3 and 18 with the simulated teacher: "did
  // carry_c_onto_b succeed? no" three times, "which action now? grasp_b",
  // a contradiction undoes it, and the same again: each answer changed the
  // model, so the repeat counts were cleared every time and the run gave up
  // after 40 changes. The change back to ranges the run already had counts
  // as a repeat now: the run escalates and stops with a message.
  for (const char* seed : {"3", "18"}) {
    test::TempDir dir("cycle");
    const fs::path file = test::source_dir() / "pipelines" / "tower.yaml";
    const auto r = test::run_cli("run '" + file.string() + "' --profile humanlike --json --seed " +
                                 seed + " --out '" + dir.path().string() + "'");
    INFO("tower seed " << seed << ": " << r.out.substr(0, 600) << r.err.substr(0, 400));
    REQUIRE((r.exit_code == 0 || r.exit_code == 1));
    const auto j = nlohmann::json::parse(r.out);
    CHECK_FALSE(j.value("gave_up", false));
  }
}

TEST_CASE("no range may widen beyond what the world's workspace makes plausible",
          "[rehearsal][refinement]") {
  const World world = World::load(test::source_dir() / "pipelines/worlds/tabletop_trash.yaml");
  const Eigen::Vector3d extent = world.workspace.sizes();
  FeatureSpec d;
  d.name = "dis_hand_trash";
  d.kind = "distance";
  const Range dd = feature_domain(d, &world);
  CHECK(dd.lo == 0.0);
  CHECK(dd.hi == Approx(extent.norm()));
  CHECK(dd.hi < 5.0);  // a pose 25 m away is no distance of this task
  CHECK_FALSE(dd.contains(25.0));
  // Refinement (Alg. 3) stays inside it: such a value widens nothing (it
  // widened a range to 27 m); a plausible one still does.
  Range r{0.1, 0.3};
  CHECK_FALSE(adapt_range(r, 25.0, 0.1, dd));
  CHECK(r == Range{0.1, 0.3});
  CHECK_FALSE(adapt_range(r, -0.5, 0.1, dd));
  CHECK(adapt_range(r, 0.5, 0.1, dd));
  CHECK(r.hi == Approx(0.55));
  FeatureSpec z;
  z.name = "dis_z_trash_trashcan";
  z.kind = "distance_z";
  const Range dz = feature_domain(z, &world);
  CHECK(dz.lo == Approx(-extent.z()));
  CHECK(dz.hi == Approx(extent.z()));
  FeatureSpec c;
  c.name = "trash_in_trashcan";
  c.kind = "containment";
  CHECK(feature_domain(c, &world) == Range{0.0, 1.0});
  CHECK(feature_domain(d, nullptr).hi == std::numeric_limits<double>::infinity());
}

namespace {

// tower.yaml with every action on its learned motion, beside the shipped world.
fs::path tower_with_learned_motions(const test::TempDir& dir) {
  const fs::path src = test::source_dir() / "pipelines";
  fs::create_directories(dir / "worlds");
  fs::copy_file(src / "worlds" / "tabletop_tower.yaml", dir / "worlds" / "tabletop_tower.yaml");
  const std::string text = std::regex_replace(test::read_text(src / "tower.yaml"),
                                              std::regex("  - \\{name: ([a-z_]+), primitive"),
                                              "  - {name: $1, motion: learned, primitive");
  REQUIRE(text.find("motion: learned") != std::string::npos);
  test::write_text(dir / "tower.yaml", text);
  return dir / "tower.yaml";
}

nlohmann::json learned_rehearsal(const test::TempDir& dir, const fs::path& pipeline, int seed) {
  const std::string demos = (dir / ("demos" + std::to_string(seed))).string();
  REQUIRE(test::run_cli("demos '" + pipeline.string() + "' --profile humanlike --seed " +
                        std::to_string(seed) + " --out '" + demos + "'")
              .exit_code == 0);
  const auto r =
      test::run_cli("learn '" + pipeline.string() + "' --json --demos '" + demos + "' --out '" +
                    (dir / ("model" + std::to_string(seed))).string() + "'");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  return nlohmann::json::parse(r.out)["rehearsal"];
}

}  // namespace

TEST_CASE("a post-condition is cut back only on what the action drives to an end of its own",
          "[rehearsal][motion]") {
  test::TempDir dir("rehearsal_cut");
  const fs::path tower = tower_with_learned_motions(dir);
  // Seed 3: the learned reach to B ends at the same distance from B in
  // every replay (it is cut there, the robot's end inside), but its
  // distance to C is wherever C stands: that range is never cut.
  const auto r = learned_rehearsal(dir, tower, 3);
  bool reach_cut = false;
  for (const auto& c : r["adapted"]) {
    const std::string why = c["why"];
    if (why.find("ends where the robot's primitive ends") == std::string::npos) continue;
    INFO(c.dump());
    CHECK(!(c["action"] == "move_to_b" && c["feature"] == "dis_hand_c"));
    const double v = c["robot_value"];
    CHECK(v >= double(c["after"][0]));
    CHECK(v <= double(c["after"][1]));
    if (c["action"] == "move_to_b" && c["feature"] == "dis_hand_b") reach_cut = true;
  }
  CHECK(reach_cut);
}

TEST_CASE("a release that people showed barely opening takes the robot's opening as its post",
          "[rehearsal][motion]") {
  test::TempDir dir("rehearsal_hand_post");
  const fs::path tower = tower_with_learned_motions(dir);
  // Seed 18: this participant lets go of B with the hand barely open and
  // half closes it again; the learner finds no change of the fingers in
  // Release-B (it has post-conditions on the blocks). The robot's release
  // opens its gripper in every replay: the finger distance joins its post,
  // and its pre-condition gives way.
  const auto r = learned_rehearsal(dir, tower, 18);
  bool learned = false;
  for (const auto& c : r["adapted"]) {
    if (c["action"] != "release_b" || c["feature"] != "dis_fingers" || c["side"] != "post")
      continue;
    INFO(c.dump());
    if (!c["before"].is_null()) continue;
    learned = true;
    CHECK(double(c["after"][0]) > 0.11);  // the gripper open, not a half-open hand
  }
  CHECK(learned);
  const YAML::Node model = YAML::LoadFile((dir / "model18" / "conditions.yaml").string());
  for (const auto& a : model["actions"])
    if (a["name"].as<std::string>() == "release_b") {
      REQUIRE(a["post"]["dis_fingers"]);
      REQUIRE(a["pre"]["dis_fingers"]);
      CHECK(a["pre"]["dis_fingers"][1].as<double>() < a["post"]["dis_fingers"][0].as<double>());
    }
}

TEST_CASE("a post range overlapping its pre range takes what the robot's motion passes beyond both",
          "[rehearsal]") {
  test::TempDir dir("rehearsal_overlap");
  // Seed 3 of clear_table: people let the block go with the hand opened by
  // 2 cm or less, so the drop's post range on the finger distance overlaps
  // its pre range. The robot's drop opens its gripper to 14 cm, past both:
  // the post range takes it (the guard then admits it) and the pre range
  // keeps the grasp widths it starts from. Before, neither could grow (the
  // other would have had to give way entirely), and the guard halted every
  // drop half open: 15 finger changes over the 20 humanlike seeds.
  const auto r = learned_rehearsal(dir, test::source_dir() / "pipelines/clear_table.yaml", 3);
  bool widened = false;
  for (const auto& c : r["adapted"]) {
    if (c["action"] != "drop(object=block)" || c["feature"] != "dis_fingers") continue;
    INFO(c.dump());
    REQUIRE(c["side"] == "post");
    REQUIRE(!c["before"].is_null());
    widened = true;
    CHECK(double(c["before"][1]) < 0.08);  // the people's opening
    CHECK(double(c["after"][0]) == double(c["before"][0]));
    CHECK(double(c["after"][1]) > 0.14);  // the gripper's
  }
  CHECK(widened);
  const YAML::Node model = YAML::LoadFile((dir / "model3" / "conditions.yaml").string());
  bool found = false;
  for (const auto& a : model["actions"])
    if (a["name"].as<std::string>() == "drop(object=block)") {
      found = true;
      const auto pre = a["pre"]["dis_fingers"], post = a["post"]["dis_fingers"];
      REQUIRE(pre);
      REQUIRE(post);
      CHECK(pre[1].as<double>() > post[0].as<double>());  // they still overlap
      CHECK(pre[1].as<double>() < 0.08);                  // the pre range did not grow
    }
  CHECK(found);
}
