// The bad-input corpus: every folder under tests/data/bad_inputs/KIND/CASE
// is one hostile input with its expectation in expect.yaml (see the README
// there). A new folder is picked up without editing this file. Each must
// answer within 2 s of CPU time (an alias bomb or a huge size would cost far
// more; the wall clock would also count the waits of a loaded machine) with
// its exit code and a one-line message naming a file.
#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>
#include <regex>

#include "support/test_util.hpp"

namespace fs = std::filesystem;
using namespace ilbert;

namespace {

std::string substitute(std::string s, const fs::path& tmp) {
  s = std::regex_replace(s, std::regex(R"(\{pipelines\})"),
                         (test::source_dir() / "pipelines").string());
  return std::regex_replace(s, std::regex(R"(\{tmp\})"), tmp.string());
}

/// Copies what `from` holds into `to`, keeping what `to` already has (the
/// case's own files replace the generated ones).
void fill_missing(const fs::path& from, const fs::path& to) {
  fs::create_directories(to);
  for (const auto& e : fs::directory_iterator(from)) {
    const fs::path target = to / e.path().filename();
    if (fs::exists(fs::symlink_status(target))) {
      if (e.is_directory() && fs::is_directory(fs::symlink_status(target)))
        fill_missing(e.path(), target);
      continue;
    }
    fs::copy(e.path(), target, fs::copy_options::recursive);
  }
}

}  // namespace

TEST_CASE("every case of the bad-input corpus answers fast with its exit code and message",
          "[bad_inputs][cli]") {
  const fs::path corpus = test::source_dir() / "tests/data/bad_inputs";
  test::TempDir gen("bad-inputs-gen");
  // What cases build on: a learned model and its recordings, made once.
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  REQUIRE(
      test::run_cli("run " + pipeline + " --no-teacher --out " + gen.path().string()).exit_code ==
      0);
  int cases = 0;
  for (const auto& kind : fs::directory_iterator(corpus)) {
    if (!kind.is_directory()) continue;
    for (const auto& c : fs::directory_iterator(kind.path())) {
      const std::string name = kind.path().filename().string() + "/" + c.path().filename().string();
      INFO(name);
      REQUIRE(fs::exists(c.path() / "expect.yaml"));
      const YAML::Node expect = YAML::LoadFile((c.path() / "expect.yaml").string());
      test::TempDir tmp("bad-input");
      const fs::path work = tmp / "case";
      fs::copy(c.path(), work, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
      for (const auto& need : expect["needs"]) {
        const std::string what = need.as<std::string>();  // model | recordings
        fill_missing(gen / what, work / what);
      }
      const std::string args = substitute(expect["run"].as<std::string>(), tmp.path());
      auto r = test::run_cli(args, "cd " + work.string() + " &&");
      INFO("ilbert " << args << "\nstderr: " << r.err);
      CHECK(r.exit_code == expect["exit"].as<int>());
      CHECK(r.cpu_seconds < 2.0);
      const std::string first = r.err.substr(0, r.err.find('\n'));
      CHECK_THAT(first, Catch::Contains(expect["message"].as<std::string>()));
      CHECK_THAT(first, Catch::Contains(expect["file"].as<std::string>()));
      CHECK_THAT(r.err, !Catch::Contains("internal error"));
      ++cases;
    }
  }
  CHECK(cases >= 15);
}
