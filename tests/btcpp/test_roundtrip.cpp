// The way back (issues 19, 31): a tree that BehaviorTree.CPP wrote
// (Tree::WriteTreeToXML, plain and with Groot2's metadata) imports into ilbert
// as the same tree with the same behaviour, for every shipped pipeline. A
// skill's ports come back in BT.CPP's order (sorted), not the pipeline's
// roles' order: the import binds them by role name.
#include <behaviortree_cpp/xml_parsing.h>

#include <catch2/catch.hpp>
#include <regex>

#include "btcpp_rig.hpp"
#include "ilbert/bt_export.hpp"
#include "ilbert/error.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

/// Whether some skill of the model has its roles out of alphabetical order
/// (sort's place(object=..,bin=..)): BT.CPP then writes them reordered.
bool has_unsorted_roles(const LearnedModel& model) {
  for (const auto& a : model.model.actions) {
    const auto open = a.name.find('(');
    if (open == std::string::npos) continue;
    std::vector<std::string> roles;
    std::string rest = a.name.substr(open + 1, a.name.size() - open - 2);
    while (!rest.empty()) {
      const auto comma = rest.find(',');
      const std::string item = rest.substr(0, comma);
      roles.push_back(item.substr(0, item.find('=')));
      rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    }
    if (!std::is_sorted(roles.begin(), roles.end())) return true;
  }
  return false;
}

}  // namespace

namespace {

/// `model` exported, loaded in BT.CPP, written back plain and with metadata,
/// imported: the same tree, the same actions, the same behaviour.
void check_round_trip(Session& session, const LearnedModel& model) {
  const std::string exported = test::exported_xml(model);
  std::vector<std::string> scenarios{""};
  for (const auto& s : session.pipeline().scenarios) scenarios.push_back(s.name);
  for (const bool metadata : {false, true}) {
    INFO((metadata ? "with metadata" : "plain"));
    const std::string written = test::written_by_btcpp(model, exported, metadata);
    if (metadata) CHECK(written.find("_uid") != std::string::npos);
    const LearnedModel back = test::with_tree(model, written);
    CHECK(test::tree_shape(back.tree, back.tree.root) ==
          test::tree_shape(model.tree, model.tree.root));
    // The same actions bound, by the pipeline's names.
    for (NodeId id : back.tree.preorder())
      if (back.tree.node(id).kind == NodeKind::Action)
        CHECK(back.tree.node(id).action_name ==
              model.model.actions.at(back.tree.node(id).action).name);
    for (const auto& scenario : scenarios) {
      INFO("scenario '" << scenario << "'");
      const auto sequence = test::recorded_features(session, model, scenario, 4);
      const auto a = test::tick_ilbert(model, sequence);
      const auto b = test::tick_ilbert(back, sequence);
      CHECK(a.status == b.status);
      CHECK(a.events == b.events);
    }
    // And BT.CPP ticks what it wrote as it ticked the original. With
    // metadata it cannot: 4.10 writes its SubTree model with a port
    // `_autoremap` that its own parser refuses (ilbert ignores that model).
    const auto sequence = test::recorded_features(session, model, "", 4);
    if (metadata)
      CHECK_THROWS_WITH(test::tick_btcpp(model, written, sequence), Catch::Contains("_autoremap"));
    else
      CHECK(test::tick_btcpp(model, written, sequence).events ==
            test::tick_btcpp(model, exported, sequence).events);
  }
}

}  // namespace

TEST_CASE("a tree BT.CPP wrote back imports as the same tree with the same behaviour",
          "[btcpp][roundtrip]") {
  auto registry = PluginRegistry::discover();
  int checked = 0, reordered = 0;
  for (const auto& file : test::shipped_pipelines()) {
    INFO(file.filename().string());
    NoProgress quiet;
    Session session(load_pipeline(file, registry.get()), *registry, quiet);
    test::TempDir dir("btcpp-roundtrip-" + file.stem().string());
    const auto learned = test::learn_for_btcpp(session, dir.path());
    if (!learned) {
      WARN(file.filename().string() << ": " << test::why_skipped(session));
      continue;
    }
    check_round_trip(session, *learned);
    if (has_unsorted_roles(*learned)) ++reordered;
    ++checked;
  }
  CHECK(checked >= 5);
  CHECK(reordered >= 1);  // a skill whose roles BT.CPP writes in another order was covered
}

TEST_CASE("the RGB-D pipeline's tree makes the same round trip through BT.CPP",
          "[btcpp_rgbd][roundtrip]") {
  // The model the rgbd_run test learned from rendered frames (a ctest fixture).
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(
      load_pipeline(test::source_dir() / "pipelines/trash_disposal_rgbd.yaml", registry.get()),
      *registry, quiet);
  REQUIRE(fs::exists(test::rgbd_model() / "bt.xml"));
  check_round_trip(session, load_model(test::rgbd_model(), session.pipeline()));
}

TEST_CASE("an action or feature the pipeline lacks is named at its line and column",
          "[btcpp][roundtrip]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(load_pipeline(test::source_dir() / "pipelines/sort.yaml", registry.get()),
                  *registry, quiet);
  test::TempDir dir("btcpp-bind-errors");
  const LearnedModel model = *test::learn_for_btcpp(session, dir.path());
  const std::string written = test::written_by_btcpp(model, test::exported_xml(model), false);
  auto error_of = [&](const std::string& xml) {
    try {
      test::with_tree(model, xml);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // A binding with a value no role has, and a feature the pipeline lacks.
  const auto bin = written.find("bin=\"bin_");
  REQUIRE(bin != std::string::npos);
  std::string bad_action = written;
  bad_action.replace(bin, 10, "bin=\"bin_z");
  const auto line_of = [](const std::string& text, std::size_t pos) {
    return 1 + std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n');
  };
  const std::string msg = error_of(bad_action);
  INFO(msg);
  CHECK(msg.find("edited.xml:" + std::to_string(line_of(bad_action, bin)) + ":") !=
        std::string::npos);
  CHECK(
      std::regex_search(msg, std::regex("edited\\.xml:\\d+:\\d+: the tree uses action 'place\\(")));
  const auto feature = written.find("feature=\"");
  REQUIRE(feature != std::string::npos);
  std::string bad_feature = written;
  bad_feature.insert(feature + 9, "no_such_");
  const std::string fmsg = error_of(bad_feature);
  INFO(fmsg);
  CHECK(fmsg.find("edited.xml:" + std::to_string(line_of(bad_feature, feature)) + ":") !=
        std::string::npos);
  CHECK(fmsg.find("feature 'no_such_") != std::string::npos);
}
