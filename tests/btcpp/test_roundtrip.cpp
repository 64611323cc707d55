// The way back (issue 19): a tree that BehaviorTree.CPP wrote
// (Tree::WriteTreeToXML, plain and with Groot2's metadata) imports into ilbert
// as the same tree with the same behaviour.
#include <behaviortree_cpp/xml_parsing.h>

#include <catch2/catch.hpp>

#include "btcpp_rig.hpp"
#include "ilbert/bt_export.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

TEST_CASE("a tree BT.CPP wrote back imports as the same tree with the same behaviour",
          "[btcpp][roundtrip]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(
      load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", registry.get()),
      *registry, quiet);
  test::TempDir dir("btcpp-roundtrip");
  const LearnedModel model = *test::learn_for_btcpp(session, dir.path());
  const std::string exported = test::exported_xml(model);
  for (const bool metadata : {false, true}) {
    INFO((metadata ? "with metadata" : "plain"));
    const std::string written = test::written_by_btcpp(model, exported, metadata);
    if (metadata) CHECK(written.find("_uid") != std::string::npos);
    const LearnedModel back = test::with_tree(model, written);
    CHECK(test::tree_shape(back.tree, back.tree.root) ==
          test::tree_shape(model.tree, model.tree.root));
    for (const std::string scenario : {"", "reactivity_drop"}) {
      const auto sequence = test::recorded_features(session, model, scenario, 4);
      const auto a = test::tick_ilbert(model, sequence);
      const auto b = test::tick_ilbert(back, sequence);
      CHECK(a.status == b.status);
      CHECK(a.events == b.events);
    }
  }
}
