// The learned tree inside BehaviorTree.CPP (issue 15): every shipped
// pipeline's learned bt.xml loads in BT.CPP 4 with ilbert_btcpp's nodes, and
// ticked in both runtimes on the same feature sequence it gives the same root
// status on every tick and the same action starts and halts.
#include <catch2/catch.hpp>

#include "btcpp_rig.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

/// Both runtimes on the feature sequences the simulator showed the tree in
/// every scenario (actions halted by disturbances included). Returns the
/// halts seen: a tree whose guards never halt an action in these runs has
/// none, and the halts are checked where other pipelines have them.
long check_equivalence(Session& session, const LearnedModel& model) {
  const std::string xml = test::exported_xml(model);
  std::vector<std::string> scenarios{""};
  for (const auto& s : session.pipeline().scenarios) scenarios.push_back(s.name);
  long halts = 0, starts = 0;
  for (const auto& scenario : scenarios) {
    INFO("scenario '" << scenario << "'");
    const auto sequence = test::recorded_features(session, model, scenario, 3);
    const auto ours = test::tick_ilbert(model, sequence);
    const auto theirs = test::tick_btcpp(model, xml, sequence);
    REQUIRE(ours.status.size() == theirs.status.size());
    for (std::size_t t = 0; t < ours.status.size(); ++t) {
      INFO("tick " << t + 1);
      REQUIRE(ours.status[t] == theirs.status[t]);
    }
    CHECK(ours.events == theirs.events);
    for (const auto& e : ours.events) {
      starts += e.find(" start ") != std::string::npos;
      halts += e.find(" halt ") != std::string::npos;
    }
  }
  CHECK(starts > 0);
  return halts;
}

}  // namespace

TEST_CASE("every shipped pipeline's learned tree ticks the same in BT.CPP and in ilbert",
          "[btcpp]") {
  auto registry = PluginRegistry::discover();
  int checked = 0;
  long halts = 0;
  for (const auto& file : test::shipped_pipelines()) {
    INFO(file.filename().string());
    NoProgress quiet;
    Session session(load_pipeline(file, registry.get()), *registry, quiet);
    test::TempDir dir("btcpp-" + file.stem().string());
    const auto learned = test::learn_for_btcpp(session, dir.path());
    if (!learned) {
      WARN(file.filename().string() << ": " << test::why_skipped(session));
      continue;
    }
    halts += check_equivalence(session, *learned);
    ++checked;
  }
  CHECK(checked >= 2);
  CHECK(halts > 0);  // reactivity: guards halted running actions, and both runtimes agree
}

TEST_CASE("the RGB-D pipeline's learned tree ticks the same in BT.CPP and in ilbert",
          "[btcpp_rgbd]") {
  // The model the rgbd_run test learned from rendered frames (a ctest fixture).
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(
      load_pipeline(test::source_dir() / "pipelines/trash_disposal_rgbd.yaml", registry.get()),
      *registry, quiet);
  REQUIRE(fs::exists(test::rgbd_model() / "bt.xml"));
  CHECK(check_equivalence(session, load_model(test::rgbd_model(), session.pipeline())) > 0);
}

TEST_CASE("a tree whose actions follow learned motions loads in BT.CPP with their references",
          "[btcpp][motion]") {
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Pipeline p = load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", registry.get());
  for (const char* name : {"move_to_trash", "move_to_trashcan"})
    set_motion(p, p.actions[static_cast<std::size_t>(p.action_index(name))], "learned");
  Session session(std::move(p), *registry, quiet);
  test::TempDir dir("btcpp-motions");
  const auto learned = test::learn_for_btcpp(session, dir.path());
  REQUIRE(learned);
  REQUIRE(learned->motions.size() == 2);
  const std::string xml = test::exported_xml(*learned);
  CHECK(xml.find("motion=\"move_to_trash\"") != std::string::npos);
  const auto sequence = test::recorded_features(session, *learned, "", 1);
  const auto ours = test::tick_ilbert(*learned, sequence);
  const auto theirs = test::tick_btcpp(*learned, xml, sequence);
  CHECK(ours.status == theirs.status);
  CHECK(ours.events == theirs.events);
  // Every node of a learned action that started read its motion's name; the
  // fixed actions have none.
  std::set<std::string> started;
  for (const auto& e : theirs.events)
    for (const char* a : {"move_to_trash", "move_to_trashcan"})
      if (e.size() > std::string(a).size() &&
          e.compare(e.size() - std::string(a).size(), std::string::npos, a) == 0 &&
          e.find(" start ") != std::string::npos)
        started.insert(a);
  CHECK(started.count("move_to_trash") == 1);
  CHECK(theirs.motions == started);
  // And the importer takes the file back.
  CHECK(test::with_tree(*learned, xml).tree.nodes.size() == learned->tree.nodes.size());
}
