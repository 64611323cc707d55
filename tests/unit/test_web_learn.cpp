// Learn from the web page is one step (docs/reliability.md): `ilbert serve`
// killed (kill -9, ILBERT_KILL_AT) at any point of /api/learn leaves the
// folder with the old refined model and its history, or the new model with
// none; the demonstrations survive either way.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "ilbert/refinement.hpp"
#include "ilbert/session.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"
#include "support/web_rig.hpp"

namespace fs = std::filesystem;
using namespace ilbert;

namespace {

/// `ilbert serve` on `model` with ILBERT_KILL_AT=`point`; asks /api/learn
/// and returns whether the server was killed.
bool learn_killed_at(const std::string& point, const fs::path& model) {
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  int out[2];
  REQUIRE(::pipe(out) == 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::setenv("ILBERT_KILL_AT", point.c_str(), 1);
    dup2(out[1], 1);
    const int null = ::open("/dev/null", O_WRONLY);
    dup2(null, 2);
    ::close(out[0]);
    execl(ILBERT_CLI, ILBERT_CLI, "--json", "serve", pipeline.c_str(), "--model", model.c_str(),
          "--port", "0", static_cast<char*>(nullptr));
    _exit(127);
  }
  ::close(out[1]);
  FILE* f = ::fdopen(out[0], "r");
  char line[1024] = {};
  const bool started = std::fgets(line, sizeof line, f) != nullptr;
  std::fclose(f);
  if (started) {
    const auto info = nlohmann::json::parse(line);
    const std::string url = info["url"];
    const int port = std::stoi(url.substr(url.rfind(':') + 1));
    const std::string token = info["token"];
    // A learn under a sanitizer on a loaded machine may take a minute; the
    // answer (or the hang-up of a server killed at its point) is waited for.
    const auto a = test::http(port, "POST", "/api/learn",
                              {{"X-Ilbert-Token", token}, {"Content-Type", "application/json"}},
                              "{}", true, 300000);
    INFO(a.body);
    if (a.status != 0) CHECK(a.status == 200);  // answered: not killed, learned
  }
  // Killed by its fault point, or stopped now: SIGTERM after 3 s (a killed
  // server is reaped by then), SIGKILL only if it has not ended 60 s later
  // (a hang's bound; such a kill counts as no kill below).
  int status = 0;
  const auto t0 = std::chrono::steady_clock::now();
  bool termed = false, forced = false;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    const auto waited = std::chrono::steady_clock::now() - t0;
    if (!termed && waited > std::chrono::seconds(3)) termed = ::kill(pid, SIGTERM) == 0;
    if (!forced && waited > std::chrono::seconds(63)) forced = ::kill(pid, SIGKILL) == 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  // By its fault point: not by this loop's SIGKILL.
  const bool killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL && !forced;
  return killed;
}

}  // namespace

TEST_CASE("kill -9 during a web learn leaves the old model with its history, or the new one",
          "[web][crash]") {
  test::TempDir dir("web-learn-crash");
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  // A refined model (history.jsonl) and the demonstrations it was learned from.
  const auto run = test::run_cli("run " + pipeline + " --scenario lid_on_can --seed 4 --out " +
                                 (dir / "run").string());
  REQUIRE(run.exit_code <= 1);
  fs::create_directories(dir / "old");
  fs::copy(dir / "run" / "model", dir / "old", fs::copy_options::recursive);
  int n = 0;
  for (const auto& rec : find_recordings(dir / "run" / "recordings")) {
    const fs::path demo = dir / "old" / "recordings" / ("demo_" + std::to_string(++n));
    fs::create_directories(demo);
    fs::copy(rec, demo / rec.filename(), fs::copy_options::recursive);
  }
  test::TrashSession trash;
  const ModelStore old = ModelStore::open(dir / "old", trash.session.pipeline());
  REQUIRE(!old.history().empty());

  int kept_old = 0, got_new = 0;
  for (const std::string point :
       {"atomic-write:1", "atomic-write:2", "atomic-write:3", "atomic-write:4", "learn-staged:1",
        "learn-swapped:1", "none:1"}) {
    INFO(point);
    const fs::path model = dir / "model";
    fs::remove_all(model);
    fs::copy(dir / "old", model, fs::copy_options::recursive);
    const bool killed = learn_killed_at(point, model);
    CHECK(killed == (point != "none:1"));
    // The folder opens, as one model or the other.
    const ModelStore after = ModelStore::open(model, trash.session.pipeline());
    if (after.model().revision == old.model().revision) {
      ++kept_old;
      CHECK(after.history().size() == old.history().size());
      CHECK(after.model().model.actions == old.model().model.actions);
    } else {
      ++got_new;
      CHECK(after.model().revision == 0);
      CHECK(after.history().empty());
      CHECK(!fs::exists(model / "history.jsonl"));
    }
    int demos = 0;
    for (const auto& e : fs::directory_iterator(model / "recordings"))
      demos += static_cast<int>(find_recordings(e.path()).size());
    CHECK(demos == n);
    // No staging folder outlives the next start.
    test::WebServer server(model);
    REQUIRE(server.port() > 0);
    for (const auto& e : fs::directory_iterator(dir.path()))
      CHECK(e.path().filename().string().find(".learn-") == std::string::npos);
  }
  CHECK(kept_old >= 5);  // every kill before the swap
  CHECK(got_new == 2);   // after it, and the learn that was not killed
}
