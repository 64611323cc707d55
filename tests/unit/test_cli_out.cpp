// --out of demos, learn and run: a folder holding an earlier result is
// refused (exit 2) unless --force, which removes only what the command
// writes, so no old history.jsonl or recording outlives the command.
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

std::string pipeline() { return (test::source_dir() / "pipelines/trash_disposal.yaml").string(); }

int recordings_in(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += fs::exists(e.path() / "meta.yaml");
  return n;
}

}  // namespace

TEST_CASE("demos and learn refuse a non-empty --out unless --force, which clears it",
          "[cli][out]") {
  test::TempDir dir("cli-out");
  const fs::path demos = dir / "demos", model = dir / "model";
  auto r = test::run_cli("demos " + pipeline() + " --out " + demos.string() + " --participants 2");
  REQUIRE(r.exit_code == 0);
  const int two = recordings_in(demos);
  REQUIRE(two > 0);
  r = test::run_cli("demos " + pipeline() + " --out " + demos.string() + " --participants 1");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find(demos.string() + ": --out is not empty") != std::string::npos);
  CHECK(r.err.find("--force") != std::string::npos);
  CHECK(recordings_in(demos) == two);
  // --force: the second participant's recordings are gone, learn cannot use them.
  r = test::run_cli("demos " + pipeline() + " --out " + demos.string() +
                    " --participants 1 --force");
  REQUIRE(r.exit_code == 0);
  CHECK(recordings_in(demos) == two / 2);

  r = test::run_cli("learn " + pipeline() + " --demos " + demos.string() + " --out " +
                    model.string());
  REQUIRE(r.exit_code == 0);
  // A history of an earlier model, which execute would replay onto the new one.
  test::write_text(model / "history.jsonl", "{}\n");
  r = test::run_cli("learn " + pipeline() + " --demos " + demos.string() + " --out " +
                    model.string());
  CHECK(r.exit_code == 2);
  CHECK(r.err.find(model.string() + ": --out is not empty") != std::string::npos);
  CHECK(fs::exists(model / "history.jsonl"));
  r = test::run_cli("learn " + pipeline() + " --demos " + demos.string() + " --out " +
                    model.string() + " --force");
  REQUIRE(r.exit_code == 0);
  CHECK_FALSE(fs::exists(model / "history.jsonl"));
  CHECK(fs::exists(model / "bt.xml"));

  // Something learn does not write: --force refuses and removes nothing.
  test::write_text(model / "notes.txt", "mine\n");
  r = test::run_cli("learn " + pipeline() + " --demos " + demos.string() + " --out " +
                    model.string() + " --force");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find((model / "notes.txt").string() + ": not written by `ilbert learn`") !=
        std::string::npos);
  CHECK(fs::exists(model / "notes.txt"));
  CHECK(fs::exists(model / "conditions.yaml"));
  // A recordings folder is not a model folder either.
  r = test::run_cli("learn " + pipeline() + " --demos " + demos.string() + " --out " +
                    demos.string() + " --force");
  CHECK(r.exit_code == 2);
  CHECK(recordings_in(demos) == two / 2);
}

TEST_CASE("run refuses a non-empty --out unless --force", "[cli][out]") {
  test::TempDir dir("cli-run-out");
  const fs::path out = dir / "run";
  const std::string cmd = "--json run " + pipeline() + " --out " + out.string() + " --no-teacher";
  auto r = test::run_cli(cmd);
  REQUIRE(r.exit_code != 2);
  test::write_text(out / "model" / "history.jsonl", "{}\n");
  r = test::run_cli(cmd);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("--out is not empty") != std::string::npos);
  r = test::run_cli(cmd + " --force");
  CHECK(r.exit_code != 2);
  CHECK(nlohmann::json::parse(r.out)["revision"] == 0);
  CHECK_FALSE(fs::exists(out / "model" / "history.jsonl"));
}

TEST_CASE("a refused learn leaves no .lock behind; --out naming a file is bad input",
          "[cli][out]") {
  test::TempDir dir("cli-out-lock");
  const fs::path empty = dir / "no_demos", model = dir / "out" / "model";
  fs::create_directories(empty);
  // Refused (no demonstrations): neither the lock nor the folder it made stay.
  auto r = test::run_cli("learn " + pipeline() + " --demos " + empty.string() + " --out " +
                         model.string());
  CHECK(r.exit_code == 2);
  CHECK_FALSE(fs::exists(model / ".lock"));
  CHECK_FALSE(fs::exists(model));
  // Refused (not empty, no --force): the folder and its file stay, no .lock.
  fs::create_directories(model);
  test::write_text(model / "notes.txt", "mine\n");
  r = test::run_cli("learn " + pipeline() + " --demos " + empty.string() + " --out " +
                    model.string());
  CHECK(r.exit_code == 2);
  CHECK_FALSE(fs::exists(model / ".lock"));
  CHECK(fs::exists(model / "notes.txt"));
  // --out is a file, or below one: exit 2 naming it, not 3 "Not a directory".
  test::write_text(dir / "file", "x\n");
  for (const fs::path out : {dir / "file", dir / "file" / "model"}) {
    r = test::run_cli("learn " + pipeline() + " --demos " + empty.string() + " --out " +
                      out.string());
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("a file is in the way") != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  }
}
