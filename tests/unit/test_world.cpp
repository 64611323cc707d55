// World files: the shipped trash world loads with its defaults; bad worlds
// fail with every problem at its file and line.
#include <catch2/catch.hpp>
#include <fstream>

#include "ilbert/world.hpp"
#include "support/test_util.hpp"

using namespace ilbert;

namespace {

std::filesystem::path bad_world(const std::string& name) {
  return test::source_dir() / "tests/data/bad_worlds" / (name + ".yaml");
}

// The problems World::load reports for `file` (one InputError or several).
std::vector<InputError> load_errors(const std::filesystem::path& file) {
  try {
    World::load(file);
  } catch (const InputErrors& e) {
    return e.errors();
  } catch (const InputError& e) {
    return {e};
  }
  return {};
}

bool has_error(const std::vector<InputError>& errors, int line, const std::string& phrase) {
  for (const auto& e : errors)
    if (e.where().line == line && e.message().find(phrase) != std::string::npos) return true;
  return false;
}

std::string describe(const std::vector<InputError>& errors) {
  std::string s;
  for (const auto& e : errors) s += std::string(e.what()) + "\n";
  return s;
}

}  // namespace

TEST_CASE("the trash world loads with shapes, fixtures and filled defaults", "[world]") {
  const World w = World::load(test::source_dir() / "pipelines/worlds/tabletop_trash.yaml");
  CHECK(w.name == "tabletop_trash");
  const WorldEntity* trash = w.find("trash");
  REQUIRE(trash);
  REQUIRE(trash->shape);
  CHECK(trash->shape->kind == Shape::Kind::Box);
  CHECK(trash->shape->size.isApprox(Eigen::Vector3d(0.06, 0.045, 0.10)));
  CHECK_FALSE(trash->fixture);
  CHECK(trash->randomize_hi.y() == Approx(0.15));
  CHECK(trash->where.line > 0);

  const WorldEntity* can = w.find("trashcan");
  REQUIRE(can);
  CHECK(can->fixture);
  CHECK(can->shape->hollow);
  CHECK(can->shape->wall == Approx(0.005));
  CHECK(w.find("lid")->extra["grasp_width"].as<double>() == Approx(0.03));
  CHECK(w.find("hand.wrist") == nullptr);  // landmarks are the backend's

  REQUIRE(w.sections.count("gripper"));
  CHECK(w.sections.at("gripper")["stroke"].as<double>() == Approx(0.13));
  REQUIRE(w.sections.count("physics"));
  CHECK(w.sections.at("physics")["gravity"].as<double>() == Approx(9.81));
}

TEST_CASE("absent gripper and physics sections get every default", "[world]") {
  test::TempDir dir("world_defaults");
  test::write_text(
      dir / "w.yaml",
      "ilbert: 1\nname: tiny\nentities:\n"
      "  - {name: cube, shape: {kind: box, size: [0.1, 0.1, 0.1]}, position: [0, 0, 0.05]}\n");
  const World w = World::load(dir / "w.yaml");
  CHECK(w.sections.at("gripper")["reported_max_distance"].as<double>() == Approx(0.14));
  CHECK(w.sections.at("gripper")["home"].size() == 3);
  CHECK(w.sections.at("physics")["fall_step"].as<double>() == Approx(0.01));
  CHECK(w.find("cube")->shape->offset.isZero());
  CHECK(w.find("cube")->initial.orientation.isApprox(Eigen::Quaterniond::Identity()));
}

TEST_CASE("bad world files report file, line and a clear reason", "[world]") {
  struct Case {
    const char* file;
    int line;
    const char* phrase;
  };
  const Case cases[] = {
      {"negative_size", 7, "non-positive size"},
      {"unknown_key", 6, "unknown key 'postion'"},
      {"duplicate_entity", 8, "duplicate entity 'trash'"},
      {"missing_radius", 6, "needs 'radius'"},
      {"hollow_sphere", 6, "cannot be hollow"},
      {"randomize_order", 8, "is above hi"},
      {"wrong_version", 2, "ilbert"},
  };
  for (const auto& c : cases) {
    INFO(c.file);
    const auto errors = load_errors(bad_world(c.file));
    INFO(describe(errors));
    REQUIRE_FALSE(errors.empty());
    CHECK(errors.front().where().file.find(std::string(c.file) + ".yaml") != std::string::npos);
    CHECK(has_error(errors, c.line, c.phrase));
  }
}

TEST_CASE("every problem of a world is reported at once", "[world]") {
  test::TempDir dir("world_many");
  test::write_text(
      dir / "w.yaml",
      "ilbert: 1\nname: many\nentities:\n"
      "  - {name: a, shape: {kind: box, size: [0.1, -0.1, 0.1]}, position: [0, 0, 0]}\n"
      "  - {name: b, shape: {kind: sphere, radius: 0}, position: [0, 0, 0]}\n");
  const auto errors = load_errors(dir / "w.yaml");
  INFO(describe(errors));
  CHECK(has_error(errors, 4, "non-positive size"));
  CHECK(has_error(errors, 5, "non-positive radius"));
}

TEST_CASE("a world that is not YAML is an error at its position", "[world]") {
  test::TempDir dir("world_yaml");
  test::write_text(dir / "w.yaml", "ilbert: 1\nname: [unclosed\n");
  const auto errors = load_errors(dir / "w.yaml");
  REQUIRE(errors.size() == 1);
  CHECK(errors.front().where().line > 0);
  CHECK(errors.front().message().find("YAML syntax error") != std::string::npos);
}

TEST_CASE("a pipeline whose world has a negative size fails validation with exit 2",
          "[world][cli]") {
  test::TempDir dir("world_cli");
  const auto pipeline = test::source_dir() / "pipelines/trash_disposal.yaml";
  std::string text;
  {
    std::ifstream in(pipeline);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::string from = "world: worlds/tabletop_trash.yaml";
  REQUIRE(text.find(from) != std::string::npos);
  text.replace(text.find(from), from.size(), "world: " + bad_world("negative_size").string());
  test::write_text(dir / "p.yaml", text);
  const auto r = test::run_cli("validate " + (dir / "p.yaml").string());
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("negative_size.yaml:7:") != std::string::npos);
}
