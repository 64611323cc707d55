// The learner's defaults (the setting measured on people's demonstrations,
// docs/tasks.md) on the shipped tasks: what they learn stays inside every
// feature's domain, and the trash task learned with them gets through the
// paper's release-height failure with the simulated teacher.
#include <catch2/catch.hpp>

#include "ilbert/features.hpp"
#include "ilbert/session.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

/// pipelines/NAME.yaml with its learner stage on the learner's defaults,
/// written into `dir` (the world path made absolute).
fs::path on_defaults(const std::string& name, const fs::path& dir) {
  std::string yaml = test::read_text(test::source_dir() / "pipelines" / (name + ".yaml"));
  const std::string world = "world: worlds/";
  REQUIRE(yaml.find(world) != std::string::npos);
  yaml.replace(yaml.find(world), world.size(),
               "world: " + (test::source_dir() / "pipelines/worlds").string() + "/");
  const auto at = yaml.find("  learner: {plugin: ilbert_conditions");
  REQUIRE(at != std::string::npos);
  const auto end = yaml.find('\n', at);
  yaml.replace(at, end - at, "  learner: {plugin: ilbert_conditions}");
  const fs::path out = dir / (name + ".yaml");
  test::write_text(out, yaml);
  return out;
}

}  // namespace

TEST_CASE("the learner's defaults: no learned range leaves its feature's domain",
          "[conditions][domain]") {
  // trash, seed 1: release_trash.pre dis_xy_trash_trashcan was
  // [-0.0049, 0.0115]: the start cluster's tau/2 margin below 0 on a range
  // already wider than tau, which the tau widening then left as it was
  // (seed 5 once ended in [-0.0097, 0.0053] after tau widening).
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  for (const std::string name : {"trash_disposal", "tower", "sort", "clear_table", "pick_place"}) {
    test::TempDir dir("default-domain");
    Session session(load_pipeline(on_defaults(name, dir.path()), registry.get()), *registry, quiet);
    std::vector<Range> domains;
    for (const auto& f : condition_feature_specs(session.pipeline()))
      domains.push_back(feature_domain(f));
    for (const char* profile : {"careful", "humanlike"}) {
      for (std::uint64_t seed : {1, 5, 9}) {
        DemoRequest req;
        req.out_dir = dir / (std::string(profile) + std::to_string(seed));
        req.demos_per_participant = 3;
        req.seed = seed;
        req.profile = profile;
        INFO(name << " " << profile << " seed " << seed);
        LearnedModel m;
        try {
          m = session.learn(session.prepare_all(session.make_demos(req)));
        } catch (const UnplannedError& e) {
          // No tree (tower humanlike seed 9: backchaining does not converge,
          // docs/tasks.md); the learned conditions are checked all the same.
          WARN(name << " " << profile << " seed " << seed << ": " << e.what());
          m = e.model();
        }
        REQUIRE(domains.size() == m.model.features.size());
        const auto check = [&](const ConditionSet& set, const std::string& where) {
          for (const auto& c : set) {
            const Range& d = domains[static_cast<std::size_t>(c.feature)];
            INFO(name << " " << profile << " seed " << seed << " " << where << " "
                      << m.model.features[c.feature] << " [" << c.range.lo << ", " << c.range.hi
                      << "]");
            CHECK(c.range.lo >= d.lo);
            CHECK(c.range.hi <= d.hi);
          }
        };
        for (const auto& a : m.model.actions) {
          check(a.pre, a.name + ".pre");
          check(a.post, a.name + ".post");
        }
        for (const auto& s : m.model.starts) check(s, "start");
        check(m.model.goal, "goal");
      }
    }
  }
}

TEST_CASE("the trash task on the learner's defaults: the robot releasing higher is resolved",
          "[refinement][pipelines]") {
  // Move-to-Trash's done side kept "the trash on the table" with its own
  // pre range, so lifting the trash sent every tick back into a chain that
  // could not run; and "release instead" widened checks inside that chain,
  // never the carry's post-condition in front of the release: the dialogue
  // asked the same question until it asked for a demonstration.
  test::TempDir dir("default-release-height");
  const fs::path pipeline = on_defaults("trash_disposal", dir.path());
  for (int seed : {1, 2, 3}) {
    const auto r = test::run_cli(
        "run " + pipeline.string() + " --scenario release_height --json --force --seed " +
        std::to_string(seed) + " --out " + (dir / ("run" + std::to_string(seed))).string());
    INFO("seed " << seed << ": " << r.out << r.err);
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("\"success\":true") != std::string::npos);
  }
}

TEST_CASE("G holds where an object was set down as high as it started", "[conditions][goal]") {
  // clear_table: each object is lifted and set down on a mat as high as the
  // table, so its height above the spot ends where it started and was no
  // change of G; only the last object's came in, from the last action's
  // post-condition. Without the others "the block on its spot" held while
  // the block was still carried above the spot: the tree went on to the can
  // with the block in the hand (humanlike seed 12).
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(load_pipeline(test::source_dir() / "pipelines/clear_table.yaml", registry.get()),
                  *registry, quiet);
  for (const auto& [profile, seed] :
       std::vector<std::pair<std::string, std::uint64_t>>{{"careful", 1}, {"humanlike", 12}}) {
    test::TempDir dir("put-back");
    DemoRequest req;
    req.out_dir = dir.path();
    req.demos_per_participant = 3;
    req.seed = seed;
    req.profile = profile;
    const LearnedModel m = session.learn(session.prepare_all(session.make_demos(req)));
    for (const std::string f : {"dis_z_block_spot", "dis_z_can_spot", "dis_z_ball_spot"}) {
      INFO(profile << " seed " << seed << ": " << f);
      const auto at = std::find(m.model.features.begin(), m.model.features.end(), f);
      REQUIRE(at != m.model.features.end());
      const Condition* c =
          find_condition(m.model.goal, static_cast<int>(at - m.model.features.begin()));
      REQUIRE(c);
      CHECK(c->range.contains(0.0));  // on the mat, as on the table
      CHECK(c->range.hi < 0.05);      // not carried above it
    }
  }
}
