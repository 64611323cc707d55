// A tree the user split into SubTrees keeps the split (issue 31): Groot2's
// "create subtree" moves an action's fallback into <BehaviorTree
// ID="MoveToTrash"> and leaves <SubTree ID="MoveToTrash"/>; `ilbert
// execute` refines it twice (pregrasp_above widens move_to_trash's
// post-condition, which lives in the SubTree) and writes bt.xml back with
// the SubTree, the change inside it; BT.CPP loads and ticks the result as
// ilbert does.
#include <catch2/catch.hpp>
#include <fstream>
#include <sstream>

#include "btcpp_rig.hpp"
#include "ilbert/bt_export.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

/// The element that starts at line `open` of `xml` (one element per line,
/// as ilbert writes) moved into a <BehaviorTree ID=id> of its own, a
/// <SubTree ID=id/> in its place: what Groot2 does.
std::string into_subtree(const std::string& xml, const std::string& open, const std::string& id) {
  const auto start = xml.find(open);
  REQUIRE(start != std::string::npos);
  const auto line_start = xml.rfind('\n', start) + 1;
  const std::string indent = xml.substr(line_start, start - line_start);
  const auto end = xml.find("\n" + indent + "</ReactiveFallback>", start);
  REQUIRE(end != std::string::npos);
  const auto after = xml.find('\n', end + 1);
  const std::string element = xml.substr(line_start, after - line_start + 1);
  std::string out =
      xml.substr(0, line_start) + indent + "<SubTree ID=\"" + id + "\"/>\n" + xml.substr(after + 1);
  const auto trees_end = out.find("  <TreeNodesModel>");
  out.insert(trees_end, "  <BehaviorTree ID=\"" + id + "\">\n" + element + "  </BehaviorTree>\n");
  return out;
}

/// The text of <BehaviorTree ID=id> in `xml`.
std::string tree_text(const std::string& xml, const std::string& id) {
  const auto at = xml.find("<BehaviorTree ID=\"" + id + "\">");
  if (at == std::string::npos) return "";
  return xml.substr(at, xml.find("</BehaviorTree>", at) - at);
}

}  // namespace

TEST_CASE("a SubTree of the user's survives two refinements and BT.CPP loads the result",
          "[btcpp][subtrees]") {
  const fs::path pipeline = test::source_dir() / "pipelines/trash_disposal.yaml";
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(load_pipeline(pipeline, registry.get()), *registry, quiet);
  test::TempDir dir("btcpp-subtrees");
  const LearnedModel learned = *test::learn_for_btcpp(session, dir.path());
  const fs::path model = dir / "model";
  save_model(learned, model);
  const std::string edited =
      into_subtree(test::read_text(model / "bt.xml"), "<ReactiveFallback name=\"move_to_trash\">",
                   "MoveToTrash");
  { std::ofstream(model / "bt.xml") << edited; }
  const std::string before = tree_text(edited, "MoveToTrash");
  REQUIRE(before.find("<move_to_trash/>") != std::string::npos);

  for (const std::string seed : {"1", "2"}) {
    const auto r =
        test::run_cli("execute " + pipeline.string() + " --scenario pregrasp_above --seed " + seed +
                      " --model " + model.string());
    INFO(r.out << r.err);
    REQUIRE(r.exit_code == 0);
  }
  const std::string after = test::read_text(model / "bt.xml");
  INFO(after);
  // Refined (the history has changes past the import), split as the user split it.
  const std::string history = test::read_text(model / "history.jsonl");
  CHECK(history.find("\"changes\":[{") != std::string::npos);
  // Imported once: the second run read back what the first wrote as ilbert's.
  const auto imported = history.find("\"failure\":\"imported\"");
  CHECK(imported != std::string::npos);
  CHECK(history.find("\"failure\":\"imported\"", imported + 1) == std::string::npos);
  CHECK(after.find("<SubTree ID=\"MoveToTrash\"/>") != std::string::npos);
  const std::string inside = tree_text(after, "MoveToTrash");
  CHECK(inside.find("<move_to_trash/>") != std::string::npos);
  CHECK(tree_text(after, "MainTree").find("<move_to_trash/>") == std::string::npos);
  CHECK(inside != before);  // the refinement's change is inside the SubTree

  // BT.CPP loads it and ticks it as ilbert does.
  const LearnedModel back = test::with_tree(learned, after);
  const auto sequence = test::recorded_features(session, learned, "", 5);
  const auto ours = test::tick_ilbert(back, sequence);
  const auto theirs = test::tick_btcpp(learned, after, sequence);
  CHECK(ours.status == theirs.status);
  CHECK(ours.events == theirs.events);
  CHECK(!ours.events.empty());
}
