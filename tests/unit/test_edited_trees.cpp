// A tree edited by hand (tests/data/edited_trees: decorators, reordered
// checks, subtrees with port remapping) runs with `ilbert execute --model`,
// the refinement engine changes its conditions without undoing the edit, and
// history.jsonl records that the tree came from outside (issue 19).
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ilbert/bt_export.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

std::vector<nlohmann::json> history(const fs::path& model) {
  std::vector<nlohmann::json> out;
  std::ifstream in(model / "history.jsonl");
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

// The structure without the ranges (which refinement changes): kinds,
// names, ports, features, actions, in order.
std::string structure(const BehaviorTree& t, NodeId id) {
  const BtNode& n = t.node(id);
  std::string s = std::string(node_kind_name(n.kind)) + ":" + n.name;
  if (n.param) s += "#" + std::to_string(n.param);
  if (n.kind == NodeKind::RangeCondition) s += "(" + n.feature + ")";
  if (n.kind == NodeKind::Action) s += "(" + n.action_name + ")";
  for (NodeId c : n.children) s += (c == n.children.front() ? "[" : ",") + structure(t, c);
  if (!n.children.empty()) s += "]";
  return s;
}

std::string ranges(const BehaviorTree& t) {
  std::string s;
  for (NodeId id : t.preorder())
    if (t.node(id).kind == NodeKind::RangeCondition)
      s += format_double(t.node(id).condition.range.lo) + " " +
           format_double(t.node(id).condition.range.hi) + ";";
  return s;
}

}  // namespace

TEST_CASE("a hand-edited tree runs, is refined, keeps its edit and is recorded as imported",
          "[edited_trees][cli]") {
  const fs::path data = test::source_dir() / "tests/data/edited_trees";
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  for (const std::string fixture : {"decorated.xml", "subtree.xml"}) {
    INFO(fixture);
    test::TempDir dir("edited-tree");
    const fs::path model = dir / "model";
    fs::create_directories(model);
    fs::copy_file(data / "trash/conditions.yaml", model / "conditions.yaml");
    fs::copy_file(data / fixture, model / "bt.xml");
    const BehaviorTree edited = from_btcpp_xml(test::read_text(data / fixture), fixture);

    // It runs, and a run without changes leaves the folder as it was.
    auto r = test::run_cli("execute " + pipeline + " --no-teacher --model " + model.string());
    INFO(r.err);
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.out, Catch::Contains("task done"));
    CHECK(test::read_text(model / "bt.xml") == test::read_text(data / fixture));
    CHECK(!fs::exists(model / "history.jsonl"));

    // The simulated teacher's scenario makes the engine change conditions.
    r = test::run_cli("execute " + pipeline + " --scenario pregrasp_above --model " +
                      model.string());
    CHECK(r.exit_code == 0);
    const auto records = history(model);
    REQUIRE(records.size() >= 2);
    CHECK(records[0]["failure"] == "imported");
    CHECK(records[0]["revision"] == 1);
    CHECK(records[0]["file_hash"].get<std::string>().size() == 16);
    CHECK(records[1]["failure"] != "imported");
    CHECK(!records[1]["changes"].empty());
    // The re-written bt.xml carries the edit on, with the new ranges.
    const std::string rewritten = test::read_text(model / "bt.xml");
    CHECK(rewritten.find("<!-- ilbert revision ") != std::string::npos);
    const BehaviorTree after = from_btcpp_xml(rewritten, "bt.xml");
    CHECK(structure(after, after.root) == structure(edited, edited.root));
    CHECK(ranges(after) != ranges(edited));

    // A second run does not import again; undo reverts the refinement, not the edit.
    r = test::run_cli("execute " + pipeline + " --scenario pregrasp_above --seed 2 --model " +
                      model.string());
    CHECK(r.exit_code == 0);
    for (std::size_t i = 1; i < history(model).size(); ++i)
      CHECK(history(model)[i]["failure"] != "imported");
    const std::size_t before_undo = history(model).size();
    for (std::size_t i = 1; i < before_undo; ++i)
      if (history(model)[i]["failure"] != "undo")
        CHECK(
            test::run_cli("execute " + pipeline + " --undo --model " + model.string()).exit_code ==
            0);
    CHECK(test::run_cli("execute " + pipeline + " --undo --model " + model.string()).exit_code ==
          1);  // nothing left: the import is a person's edit, never undone
    const BehaviorTree undone = from_btcpp_xml(test::read_text(model / "bt.xml"), "bt.xml");
    CHECK(structure(undone, undone.root) == structure(edited, edited.root));
    CHECK(ranges(undone) == ranges(edited));  // as imported
  }
}

TEST_CASE("a Timeout the user made too tight is named in the dialogue and the summary",
          "[edited_trees][cli]") {
  // decorated.xml with move_to_trashcan in a 450 ms Timeout: the carry takes
  // longer, so the Timeout halts it again and again and the tree goes back.
  const fs::path data = test::source_dir() / "tests/data/edited_trees";
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  test::TempDir dir("tight-timeout");
  const fs::path model = dir / "model";
  fs::create_directories(model);
  fs::copy_file(data / "trash/conditions.yaml", model / "conditions.yaml");
  std::string xml = test::read_text(data / "decorated.xml");
  const std::string carry =
      "<Repeat num_cycles=\"1\">\n"
      "                    <SequenceWithMemory>\n"
      "                      <move_to_trashcan/>\n"
      "                    </SequenceWithMemory>\n"
      "                  </Repeat>";
  const auto at = xml.find(carry);
  REQUIRE(at != std::string::npos);
  xml.replace(at, carry.size(), "<Timeout msec=\"450\"><move_to_trashcan/></Timeout>");
  { std::ofstream(model / "bt.xml") << xml; }
  const auto r = test::run_cli("-v execute " + pipeline + " --model " + model.string());
  INFO(r.out << r.err);
  const std::string named = "the Timeout (450 ms) around move_to_trashcan ran out";
  CHECK_THAT(r.err, Catch::Contains("Q: Before this, " + named));
  CHECK_THAT(r.out, Catch::Contains("why: " + named));
  CHECK_THAT(r.out, Catch::Contains("a decorator of the tree, not a learned condition"));
}
