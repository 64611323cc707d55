// Demonstrations that cannot be learned from are refused with the recording
// and the reason, never learned into a model that then fails the task.
#include <catch2/catch.hpp>
#include <fstream>
#include <regex>
#include <sstream>

#include "support/test_util.hpp"

namespace fs = std::filesystem;
using ilbert::test::run_cli;

namespace {

void spit(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

/// Every line of `text` after the header, transformed.
std::string map_rows(const std::string& text, const std::function<std::string(std::string)>& f) {
  std::stringstream in(text);
  std::string line, out;
  std::getline(in, line);
  out = line + "\n";
  while (std::getline(in, line)) out += f(line) + (line.empty() ? "" : "\n");
  return out;
}

const std::string kPipeline =
    (ilbert::test::source_dir() / "pipelines/trash_disposal.yaml").string();

}  // namespace

TEST_CASE("learn refuses demonstrations it cannot learn from, naming the recording",
          "[recording][cli]") {
  ilbert::test::TempDir tmp("unusable");
  const fs::path clean = tmp / "clean";
  REQUIRE(run_cli("demos " + kPipeline + " --out " + clean.string()).exit_code == 0);
  const fs::path victim = clean / "p01_d2";
  REQUIRE(fs::exists(victim / "poses.csv"));

  struct Case {
    std::string name, expected;
    std::function<void(const fs::path&)> spoil;
  };
  const std::vector<Case> cases = {
      {"all-NaN poses", "has no valid pose",
       [](const fs::path& r) {
         spit(r / "poses.csv",
              map_rows(ilbert::test::read_text(r / "poses.csv"), [](std::string l) {
                std::stringstream ss(l);
                std::string frame, entity;
                std::getline(ss, frame, ',');
                std::getline(ss, entity, ',');
                return frame + "," + entity + ",nan,nan,nan,0,0,0,1";
              }));
       }},
      {"an infinite pose", "outside +-1000",
       [](const fs::path& r) {
         spit(r / "poses.csv", std::regex_replace(ilbert::test::read_text(r / "poses.csv"),
                                                  std::regex("\n(5,[^,]+),[^,]+,"), "\n$1,inf,",
                                                  std::regex_constants::format_first_only));
       }},
      {"a 1e308 pose", "outside +-1000",
       [](const fs::path& r) {
         spit(r / "poses.csv", std::regex_replace(ilbert::test::read_text(r / "poses.csv"),
                                                  std::regex("\n(5,[^,]+),[^,]+,"), "\n$1,1e308,",
                                                  std::regex_constants::format_first_only));
       }},
      {"a folder in place of poses.csv", "is a directory",
       [](const fs::path& r) {
         fs::remove(r / "poses.csv");
         fs::create_directory(r / "poses.csv");
       }},
      {"a duplicated frame row", "given twice",
       [](const fs::path& r) {
         const std::string text = ilbert::test::read_text(r / "poses.csv");
         const auto second = text.find('\n') + 1;
         const std::string row = text.substr(second, text.find('\n', second) - second + 1);
         spit(r / "poses.csv", text + row);
       }},
      {"a one-frame demonstration", "a demonstration needs at least",
       [](const fs::path& r) {
         spit(r / "meta.yaml", std::regex_replace(ilbert::test::read_text(r / "meta.yaml"),
                                                  std::regex("frames: [0-9]+"), "frames: 1"));
         spit(r / "poses.csv",
              map_rows(ilbert::test::read_text(r / "poses.csv"),
                       [](std::string l) { return l.rfind("0,", 0) == 0 ? l : std::string(); }));
         spit(r / "labels.csv", "first,last,action\n0,0,move_to_trash\n");
       }},
      {"a recording of another task", "a recording of task 'sorting'",
       [](const fs::path& r) {
         spit(r / "meta.yaml", std::regex_replace(ilbert::test::read_text(r / "meta.yaml"),
                                                  std::regex("task: [a-z_]+"), "task: sorting"));
       }},
      {"fewer demonstrations than the pipeline asks for", "asks for at least 3",
       [](const fs::path& r) { fs::remove_all(r); }},
  };
  for (const auto& c : cases) {
    SECTION(c.name) {
      const fs::path demos = tmp / "demos";
      fs::remove_all(demos);
      fs::copy(clean, demos, fs::copy_options::recursive);
      c.spoil(demos / victim.filename());
      auto r = run_cli("learn " + kPipeline + " --demos " + demos.string() + " --out " +
                       (tmp / "model").string());
      INFO(r.err);
      CHECK(r.exit_code == 2);
      CHECK_THAT(r.err, Catch::Contains(c.expected));
      if (c.expected.find("asks for") == std::string::npos)
        CHECK_THAT(r.err, Catch::Contains(demos.string() + "/p01_d2"));
      CHECK_FALSE(fs::exists(tmp / "model" / "bt.xml"));
    }
  }
}

TEST_CASE("a folder without meta.yaml among recordings is skipped with a warning",
          "[recording][cli]") {
  ilbert::test::TempDir tmp("skipped");
  REQUIRE(run_cli("demos " + kPipeline + " --out " + (tmp / "demos").string()).exit_code == 0);
  fs::create_directories(tmp / "demos" / "notes");
  auto r = run_cli("learn " + kPipeline + " --demos " + (tmp / "demos").string() + " --out " +
                   (tmp / "model").string());
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.err,
             Catch::Contains((tmp / "demos" / "notes").string() + ": skipped, no meta.yaml"));
}

TEST_CASE("extract refuses NaN camera intrinsics", "[recording][cli]") {
  ilbert::test::TempDir tmp("intrinsics");
  ilbert::test::write_text(tmp / "rec" / "meta.yaml",
                           "ilbert_recording: 1\ntask: trash_disposal\nparticipant: p\ndemo: 1\n"
                           "fps: 30\nframes: 1\nentities: [trash]\n"
                           "camera: {width: 64, height: 48, fx: .nan, fy: 50, cx: 32, cy: 24}\n");
  fs::create_directories(tmp / "rec" / "color");
  fs::create_directories(tmp / "rec" / "depth");
  auto r = run_cli("extract " +
                   (ilbert::test::source_dir() / "pipelines/trash_disposal_rgbd.yaml").string() +
                   " --recording " + (tmp / "rec").string() + " --out " + (tmp / "out").string());
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains((tmp / "rec" / "meta.yaml").string()) &&
                        Catch::Contains("must be positive and finite"));
  CHECK_FALSE(fs::exists(tmp / "out"));
}
