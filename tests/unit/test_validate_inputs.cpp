// What `ilbert validate` and the readers used to let through (issue: "What
// validate lets through"): teacher rules that can never fire, each reported
// at its own line and column; implausible numbers in recordings and worlds;
// messages that name the problem instead of the parser.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// The trash pipeline's text with its worlds and models beside it in `dir`.
std::string trash_copy(const test::TempDir& dir) {
  const fs::path src = test::source_dir() / "pipelines";
  for (const char* sub : {"worlds", "models"})
    if (fs::exists(src / sub)) fs::copy(src / sub, dir / sub, fs::copy_options::recursive);
  return read(src / "trash_disposal.yaml");
}

void replace(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
}

/// "FILE:LINE:COL: " of the first occurrence of `needle` in `text`.
std::string place(const fs::path& file, const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  REQUIRE(at != std::string::npos);
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
  const auto bol = text.rfind('\n', at);
  const int col = static_cast<int>(at - (bol == std::string::npos ? 0 : bol + 1)) + 1;
  return file.string() + ":" + std::to_string(line) + ":" + std::to_string(col) + ": ";
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST_CASE("teacher rules that can never fire are errors at their line and column",
          "[validate][teacher]") {
  test::TempDir dir("validate_teacher");
  std::string text = trash_copy(dir);
  replace(text, "        - {next: move_to_trash, when: []}\n",
          "        - {next: move_to_trash, when: [\"in:trash:boxx\"]}\n"
          "        - {next: move_to_trash, when: [\"!inside:trash:trashcan\"]}\n"
          "        - {next: move_to_trash, when: [\"held:trash\", \"in:trash\"]}\n"
          "        - {next: move_to_trash, when: [\"in:trash:lid\"]}\n"
          "        - {next: dnoe, when: []}\n"
          "        - {next: move_to_trash, when: []}\n");
  // The teacher's sequences (the demos stage has its own `sequences` earlier).
  replace(text, "      sequences:\n        - [move_to_lid,",
          "      sequences:\n        - [move_to_trash, grasp_trashh]\n        - [move_to_lid,");
  const fs::path file = dir / "p.yaml";
  test::write_text(file, text);
  const auto r = test::run_cli("validate " + file.string());
  INFO(r.err);
  CHECK(r.exit_code == 2);
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"\"in:trash:boxx\"", "unknown entity 'boxx'"},
      {"\"!inside:trash:trashcan\"", "unknown fact 'inside'"},
      {"\"in:trash\"]", "in takes 2 entities, not 1"},
      {"\"in:trash:lid\"", "nothing is ever in lid, which is not hollow"},
      {"dnoe", "unknown action 'dnoe' (did you mean 'done'?)"},
      {"grasp_trashh", "unknown action 'grasp_trashh'"}};
  for (const auto& [needle, message] : expected) {
    INFO(needle);
    const std::string at = place(file, text, needle);
    CHECK(r.err.find(at) != std::string::npos);
    CHECK(r.err.find(message) != std::string::npos);
  }
  CHECK(lines(r.err) == static_cast<int>(expected.size()));  // each once, nothing else
  // The shipped pipelines' rules all pass.
  for (const char* shipped :
       {"trash_disposal.yaml", "tower.yaml", "sort.yaml", "clear_table.yaml"}) {
    INFO(shipped);
    CHECK(test::run_cli("validate " + (test::source_dir() / "pipelines" / shipped).string())
              .exit_code == 0);
  }
}

TEST_CASE("a world shape of 1e308 m is refused at its line", "[validate][world]") {
  test::TempDir dir("validate_world");
  std::string text = trash_copy(dir);
  std::string world = read(dir / "worlds/tabletop_trash.yaml");
  replace(world, "radius: 0.11", "radius: 1e308");
  test::write_text(dir / "worlds/tabletop_trash.yaml", world);
  test::write_text(dir / "p.yaml", text);
  const auto r = test::run_cli("validate " + (dir / "p.yaml").string());
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find(place(dir / "worlds/tabletop_trash.yaml", world, "1e308")) != std::string::npos);
  CHECK(r.err.find("beyond 1000 m") != std::string::npos);
}

TEST_CASE("a recording of 1e-300 frames a second is refused at its fps", "[validate][recording]") {
  test::TempDir dir("validate_fps");
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  REQUIRE(test::run_cli("demos " + pipeline + " --out " + (dir / "demos").string()).exit_code == 0);
  fs::path meta;
  for (const auto& e : fs::directory_iterator(dir / "demos"))
    if (fs::exists(e.path() / "meta.yaml")) meta = e.path() / "meta.yaml";
  REQUIRE_FALSE(meta.empty());
  std::string text = read(meta);
  const auto at = text.find("fps: ");
  REQUIRE(at != std::string::npos);
  text.replace(at, text.find('\n', at) - at, "fps: 1e-300");
  test::write_text(meta, text);
  const auto r = test::run_cli("learn " + pipeline + " --demos " + (dir / "demos").string() +
                               " --out " + (dir / "model").string());
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find(place(meta, text, "1e-300")) != std::string::npos);
  CHECK(r.err.find("not from 0.1 to 10000") != std::string::npos);
}

TEST_CASE("messages name the problem, not the parser", "[validate]") {
  test::TempDir dir("validate_messages");
  // yaml-cpp's own depth guard says "bad file".
  test::write_text(dir / "deep.yaml", "a: " + std::string(3000, '[') + std::string(3000, ']'));
  auto r = test::run_cli("validate " + (dir / "deep.yaml").string());
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("bad file") == std::string::npos);
  CHECK(r.err.find("nesting limit") != std::string::npos);
  // A count's bound is not DBL_MAX in 309 digits.
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  r = test::run_cli("demos " + pipeline + " --out " + (dir / "d").string() + " --participants 0");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("179769") == std::string::npos);
  CHECK(r.err.find("from 1 to 2147483647") != std::string::npos);
}

TEST_CASE("unknown names in demo sequences, set-up steps, scenarios are reported at their line",
          "[validate]") {
  test::TempDir dir("validate_names");
  const std::string base = trash_copy(dir);
  std::string text = base;
  replace(text, "actions: [move_to_trash, grasp_trash, move_to_trashcan, release_trash]",
          "actions: [move_to_trash, grasp_trashh, move_to_trashcan, release_trash]");
  replace(text, "        move_to_trash: {offset: [0.0, 0.0, 0.16]}",
          "        move_to_trsh: {offset: [0.0, 0.0, 0.16]}");
  replace(text, "        trash: {position: [0.45, 0.55, 0.05]",
          "        trashh: {position: [0.45, 0.55, 0.05]");
  replace(text, "- {kind: place_on, entity: lid, on: trashcan}",
          "- {kind: place_on, entity: lidd, on: trashcan}");
  replace(text, "during: move_to_trashcan, after_s", "during: move_to_trashcn, after_s");
  const fs::path file = dir / "p.yaml";
  test::write_text(file, text);
  auto r = test::run_cli("validate " + file.string());
  INFO(r.err);
  CHECK(r.exit_code == 2);
  for (const std::string needle :
       {"grasp_trashh", "move_to_trsh", "trashh: {", "lidd", "move_to_trashcn"}) {
    INFO(needle);
    CHECK(r.err.find(place(file, text, needle)) != std::string::npos);
  }
  CHECK(r.err.find(":1:1:") == std::string::npos);
  CHECK(lines(r.err) == 5);  // each once
  // A set-up step of a demo sequence.
  text = base;
  replace(text, "setup: [{place_on: {entity: lid, on: trashcan}}]",
          "setup: [{place_on: {entity: lidd, on: trashcan}}]");
  test::write_text(file, text);
  r = test::run_cli("validate " + file.string());
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find(place(file, text, "lidd")) != std::string::npos);
  CHECK(lines(r.err) == 1);
  // A key of a scenario's action override that its primitive does not take:
  // at the key, in our words (it was "FILE: ... params: document: unknown
  // key", without a line: the merge of the override made the key anew).
  text = base;
  replace(text, "        move_to_trash: {offset: [0.0, 0.0, 0.16]}",
          "        move_to_trash: {ofset: [0.0, 0.0, 0.16]}");
  test::write_text(file, text);
  r = test::run_cli("validate " + file.string());
  INFO(r.err);
  CHECK(r.err.find(place(file, text, "ofset") +
                   "action 'move_to_trash' params: unknown key 'ofset'") != std::string::npos);
  CHECK(r.err.find("document") == std::string::npos);
  CHECK(lines(r.err) == 1);
}

TEST_CASE("a value of the wrong type in conditions.yaml is named, not 'bad conversion'",
          "[validate][model]") {
  test::TempDir dir("validate_model");
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  REQUIRE(
      test::run_cli("run " + pipeline + " --no-teacher --out " + dir.path().string()).exit_code <=
      1);
  const fs::path conditions = dir / "model" / "conditions.yaml";
  std::string text = read(conditions);
  const auto at = text.find("revision: ");
  REQUIRE(at != std::string::npos);
  text.replace(at, text.find('\n', at) - at, "revision: [1, 2]");
  test::write_text(conditions, text);
  const auto r =
      test::run_cli("execute " + pipeline + " --no-teacher --model " + (dir / "model").string());
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("bad conversion") == std::string::npos);
  CHECK(r.err.find("wrong type") != std::string::npos);
  CHECK(r.err.find(conditions.string() + ":") != std::string::npos);
}
