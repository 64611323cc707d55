// Failures of the environment (a full disk, a file size limit, a denied
// permission) are exit code 3, not bad input, and leave no temporaries; a
// record is appended whole or not at all; PNG frames are sized from their
// header before decoding; seeds outside the documented range are refused.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <fstream>

#include "ilbert/error.hpp"
#include "ilbert/files.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

const std::string kPipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();

int temporaries_under(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    n += e.path().filename().string().find(".tmp-") != std::string::npos ? 1 : 0;
  return n;
}

/// A temporary as a write_file_atomic killed mid-write leaves it: the pid is
/// above Linux's largest (2^22), so no live process owns it.
fs::path stale_temporary(const fs::path& file) {
  const fs::path tmp = file.string() + ".tmp-4194305-17";
  test::write_text(tmp, "half a file");
  return tmp;
}

}  // namespace

TEST_CASE("a write the environment refuses exits 3 and leaves no temporary", "[env][cli]") {
  test::TempDir tmp("env");
  // dash counts ulimit -f in 512-byte blocks: 8 KiB, less than one poses.csv.
  auto r = test::run_cli("demos " + kPipeline + " --out " + (tmp / "out").string(),
                         "ulimit -f 16; trap '' XFSZ;");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.err, Catch::Contains("File too large") && Catch::Contains((tmp / "out").string()));
  CHECK(temporaries_under(tmp / "out") == 0);
  auto json = test::run_cli("--json demos " + kPipeline + " --out " + (tmp / "out2").string(),
                            "ulimit -f 16; trap '' XFSZ;");
  CHECK(json.exit_code == 3);
  CHECK_THAT(json.out, Catch::Contains("\"exit_code\":3"));
  auto help = test::run_cli("--help");
  CHECK_THAT(help.out, Catch::Contains("3 the environment failed"));
}

TEST_CASE("the temporaries of a killed write are swept at the next write or open", "[env][cli]") {
  test::TempDir tmp("sweep");
  const fs::path out = tmp / "out";
  REQUIRE(test::run_cli("run " + kPipeline + " --no-teacher --out " + out.string()).exit_code == 0);
  const fs::path in_recording = stale_temporary(out / "recordings" / "p01_d1" / "poses.csv");
  const fs::path in_model = stale_temporary(out / "model" / "bt.xml");
  const fs::path live =
      out / "model" / ("conditions.yaml.tmp-" + std::to_string(::getpid()) + "-1");
  test::write_text(live, "a write in progress");
  REQUIRE(test::run_cli("demos " + kPipeline + " --force --out " + (out / "recordings").string())
              .exit_code == 0);
  CHECK_FALSE(fs::exists(in_recording));
  CHECK(fs::exists(in_model));
  CHECK(test::run_cli("execute " + kPipeline + " --no-teacher --model " + (out / "model").string())
            .exit_code == 0);
  CHECK_FALSE(fs::exists(in_model));
  CHECK(fs::exists(live));  // its process (this one) is alive
}

TEST_CASE("a full disk is an EnvironmentError", "[env]") {
  CHECK_THROWS_AS(append_line_durable("/dev/full", "{}"), EnvironmentError);
}

TEST_CASE("an append cut short by a size limit is taken back whole", "[env]") {
  test::TempDir tmp("torn");
  const fs::path file = tmp / "history.jsonl";
  append_line_durable(file, R"({"revision":1})");
  const auto before = fs::file_size(file);
  const pid_t child = ::fork();
  if (child == 0) {
    // Room for 10 more bytes: the 100-byte record is written in part, then EFBIG.
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit limit{static_cast<rlim_t>(before + 10), static_cast<rlim_t>(before + 10)};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    try {
      append_line_durable(file, std::string(100, 'x'));
    } catch (const EnvironmentError&) {
      ::_exit(3);
    } catch (...) {
      ::_exit(4);
    }
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  CHECK(WEXITSTATUS(status) == 3);
  CHECK(fs::file_size(file) == before);
  append_line_durable(file, R"({"revision":2})");
  std::ifstream in(file);
  std::string a, b;
  std::getline(in, a);
  std::getline(in, b);
  CHECK(b == R"({"revision":2})");
}

TEST_CASE("a PNG frame claiming a huge size is refused from its header", "[env][cli]") {
  test::TempDir tmp("png");
  test::write_text(tmp / "rec" / "meta.yaml",
                   "ilbert_recording: 1\ntask: trash_disposal\nparticipant: p\ndemo: 1\n"
                   "fps: 30\nframes: 1\nentities: [trash]\n"
                   "camera: {width: 64, height: 48, fx: 50, fy: 50, cx: 32, cy: 24}\n");
  // A PNG signature and an IHDR chunk for 20000x20000 RGB, then nothing.
  const unsigned char header[] = {0x89, 'P',  'N', 'G', '\r', '\n', 0x1a, '\n', 0,    0, 0,
                                  13,   'I',  'H', 'D', 'R',  0,    0,    0x4e, 0x20, 0, 0,
                                  0x4e, 0x20, 8,   2,   0,    0,    0,    0,    0,    0, 0};
  for (const char* kind : {"color", "depth"}) {
    fs::create_directories(tmp / "rec" / kind);
    std::ofstream(tmp / "rec" / kind / "000000.png", std::ios::binary)
        .write(reinterpret_cast<const char*>(header), sizeof header);
  }
  // CPU time, not the wall clock: decoding 20000x20000 would cost far more,
  // while a loaded machine only makes the command wait.
  auto r = test::run_cli(
      "extract " + (test::source_dir() / "pipelines/trash_disposal_rgbd.yaml").string() +
      " --recording " + (tmp / "rec").string() + " --out " + (tmp / "out").string());
  CHECK(r.cpu_seconds < 2.0);
  CHECK_THAT(r.err, Catch::Contains("000000.png: colour frame is 20000x20000 (PNG header)"));
}

TEST_CASE("a seed outside 0..2^63-1 is refused", "[env][cli]") {
  test::TempDir tmp("seed");
  for (const std::string seed : {"-1", "123456789012345678901234", "9223372036854775808", "1.5"}) {
    INFO(seed);
    for (const std::string command : {"demos", "run"}) {
      auto r = test::run_cli(command + " " + kPipeline + " --seed " + seed + " --out " +
                             (tmp / "out").string());
      CHECK(r.exit_code == 2);
      CHECK_THAT(r.err, Catch::Contains("a seed is an integer from 0 to 9223372036854775807"));
    }
    auto e = test::run_cli("execute " + kPipeline + " --seed " + seed + " --list-scenarios");
    CHECK(e.exit_code == 2);
  }
  CHECK_FALSE(fs::exists(tmp / "out"));
  CHECK(test::run_cli("demos " + kPipeline + " --seed 9223372036854775807 --out " +
                      (tmp / "out").string())
            .exit_code == 0);
}
