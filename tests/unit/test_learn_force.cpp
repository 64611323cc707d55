// `ilbert learn --force` over a refined model is one step (docs/reliability.md,
// "Model folders"): killed (kill -9, ILBERT_KILL_AT) at any point, refused or
// failed, it leaves the old model with its whole history, or the new model
// with none; never neither, never a mix.
#include <catch2/catch.hpp>
#include <filesystem>

#include "ilbert/refinement.hpp"
#include "ilbert/session.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"

namespace fs = std::filesystem;
using namespace ilbert;

namespace {

std::string pipeline() { return (test::source_dir() / "pipelines/trash_disposal.yaml").string(); }

/// No staging folder of a learn is left beside `model`.
bool no_staging_beside(const fs::path& model) {
  for (const auto& e : fs::directory_iterator(model.parent_path()))
    if (e.path().filename().string().find(".learn-") != std::string::npos) return false;
  return true;
}

}  // namespace

TEST_CASE("kill -9 during learn --force leaves the old model with its history, or the new one",
          "[cli][crash]") {
  test::TempDir dir("learn-force-crash");
  // A refined model (history.jsonl) and the demonstrations it was learned from.
  const auto run = test::run_cli("run " + pipeline() + " --scenario lid_on_can --seed 4 --out " +
                                 (dir / "run").string());
  REQUIRE(run.exit_code <= 1);
  const fs::path demos = dir / "run" / "recordings";
  test::TrashSession trash;
  const ModelStore old = ModelStore::open(dir / "run" / "model", trash.session.pipeline());
  REQUIRE(!old.history().empty());
  const fs::path model = dir / "model";
  const auto fresh_copy = [&] {
    fs::remove_all(model);
    fs::copy(dir / "run" / "model", model, fs::copy_options::recursive);
  };
  const auto keeps_old = [&] {
    const ModelStore now = ModelStore::open(model, trash.session.pipeline());
    CHECK(now.model().revision == old.model().revision);
    CHECK(now.history().size() == old.history().size());
    CHECK(now.model().model.actions == old.model().model.actions);
  };

  int kept_old = 0, got_new = 0;
  for (const std::string point :
       {"atomic-write:1", "atomic-write:2", "atomic-write:3", "atomic-write:4", "learn-staged:1",
        "learn-swapped:1", "none:1"}) {
    INFO(point);
    fresh_copy();
    const auto r = test::run_cli("-q learn " + pipeline() + " --demos " + demos.string() +
                                     " --out " + model.string() + " --force",
                                 "ILBERT_KILL_AT=" + point);
    CHECK((r.exit_code == 0) == (point == "none:1"));  // killed, or learned
    // The folder opens, as one model or the other.
    const ModelStore after = ModelStore::open(model, trash.session.pipeline());
    if (after.model().revision == old.model().revision) {
      ++kept_old;
      keeps_old();
    } else {
      ++got_new;
      CHECK(after.model().revision == 0);
      CHECK(after.history().empty());
      CHECK(!fs::exists(model / "history.jsonl"));
    }
    // The next learn sweeps what a killed one left beside the folder.
    if (point != "none:1") {
      REQUIRE(test::run_cli("-q learn " + pipeline() + " --demos " + demos.string() + " --out " +
                            model.string() + " --force")
                  .exit_code == 0);
    }
    CHECK(no_staging_beside(model));
    CHECK(!fs::exists(model / ".lock"));
  }
  CHECK(kept_old == 5);  // every kill before the swap
  CHECK(got_new == 2);   // after it, and the learn that was not killed

  // Refused after the checks of --out (too few demonstrations): the old
  // model is kept, not removed first.
  fresh_copy();
  test::TempDir few("learn-force-few");
  fs::copy(*find_recordings(demos).begin(), few / "only", fs::copy_options::recursive);
  const auto r = test::run_cli("learn " + pipeline() + " --demos " + few.path().string() +
                               " --out " + model.string() + " --force");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("demonstrations; the pipeline asks for at least") != std::string::npos);
  keeps_old();
  CHECK(no_staging_beside(model));
}
