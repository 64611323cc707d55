// A model folder is one unit: bt.xml carries its revision and the content
// hash of the conditions.yaml it was built with, so a folder mixing the files
// of two models (a kill while learn rewrote it) is refused, not run.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "support/test_util.hpp"

namespace fs = std::filesystem;
using namespace ilbert;

TEST_CASE("a model folder mixing two models' files is refused naming both", "[model][cli]") {
  test::TempDir tmp("mixed");
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  for (const char* seed : {"1", "2"})
    REQUIRE(test::run_cli("run " + pipeline + " --no-teacher --seed " + seed + " --out " +
                          (tmp / seed).string())
                .exit_code == 0);
  for (const char* file : {"bt.xml", "conditions.yaml"}) {
    INFO(file);
    fs::remove_all(tmp / "mixed");
    fs::copy(tmp / "2" / "model", tmp / "mixed", fs::copy_options::recursive);
    fs::copy_file(tmp / "1" / "model" / file, tmp / "mixed" / file,
                  fs::copy_options::overwrite_existing);
    auto r =
        test::run_cli("execute " + pipeline + " --no-teacher --model " + (tmp / "mixed").string());
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains((tmp / "mixed" / "bt.xml").string() +
                                      ":2:1: the revision comment belongs to other "
                                      "conditions than " +
                                      (tmp / "mixed" / "conditions.yaml").string()));
  }
  // Each model by itself loads.
  CHECK(test::run_cli("execute " + pipeline + " --no-teacher --model " +
                      (tmp / "1" / "model").string())
            .exit_code == 0);
}

TEST_CASE("a second writer on a model folder fails at once, or waits with --wait", "[model][cli]") {
  test::TempDir tmp("lock");
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  REQUIRE(
      test::run_cli("run " + pipeline + " --no-teacher --out " + tmp.path().string()).exit_code ==
      0);
  const fs::path model = tmp / "model";
  // This process holds the lock, as a first `execute --model` would.
  const int fd = ::open((model / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(::flock(fd, LOCK_EX) == 0);
  const std::string execute = "execute " + pipeline + " --no-teacher --model " + model.string();
  for (const std::string command :
       {execute, "learn " + pipeline + " --force --demos " + (tmp / "recordings").string() +
                     " --out " + model.string()}) {
    auto r = test::run_cli(command);
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.err, Catch::Contains("is changing this model folder"));
  }
  std::atomic<bool> done{false};
  int waited_exit = -1;
  std::thread second([&] {
    waited_exit = test::run_cli(execute + " --wait").exit_code;
    done = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  CHECK_FALSE(done);
  ::flock(fd, LOCK_UN);
  ::close(fd);
  second.join();
  CHECK(waited_exit == 0);
}
