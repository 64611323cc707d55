// A torn last record of history.jsonl (a kill inside append_line_durable,
// before its fsync returned: never confirmed) is cut off when the folder is
// opened by its writer, its bytes kept in history.jsonl.torn, so the next
// change is appended onto a clean line (docs/reliability.md).
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <fstream>
#include <sstream>

#include "ilbert/folder_lock.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/session.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"

namespace fs = std::filesystem;
using namespace ilbert;

namespace {

/// A confirmed change: the first action's first pre-condition widened by `by`.
void widen(ModelStore& store, double by) {
  ActionModel& a = store.model().model.actions.at(0);
  Condition& c = a.pre.at(0);
  RefinementRecord r;
  r.failure = "pre_condition";
  r.resolution = "widen_pre";
  r.action = a.name;
  const Range before = c.range;
  c.range.hi += by;
  r.changes.push_back(
      RangeChange{a.name, "pre", store.model().model.features.at(c.feature), before, c.range});
  sync_tree_ranges(store.model().tree, store.model().model);
  store.commit(r);
}

}  // namespace

TEST_CASE("a torn last history record is cut off on open, kept aside, and appends go on",
          "[refinement][history]") {
  test::TrashSession trash;
  test::TempDir dir("torn");
  const Pipeline& p = trash.session.pipeline();
  save_model(trash.learn(dir / "demos", 3), dir / "model");
  const fs::path hist = dir / "model" / "history.jsonl";
  {
    ModelStore store = ModelStore::open(dir / "model", p);
    widen(store, 0.01);
    widen(store, 0.02);
  }
  const std::string whole = test::read_text(hist);
  fs::copy(dir / "model", dir / "two_changes", fs::copy_options::recursive);
  for (const std::string torn : {std::string("{\"revision\": 3, \"failure\": \"pre_con"),
                                 std::string("{\"revision\": 3}"), std::string("not json\n")}) {
    INFO(torn);
    fs::remove_all(dir / "model");
    fs::copy(dir / "two_changes", dir / "model", fs::copy_options::recursive);
    std::ofstream(hist, std::ios::binary | std::ios::trunc) << whole << torn;
    {
      FolderLock lock(dir / "model", false);  // as execute and serve hold it
      ModelStore store = ModelStore::open(dir / "model", p);
      CHECK(store.history().size() == 2);
      CHECK(test::read_text(hist) == whole);
      std::string kept = torn;
      if (kept.back() != '\n') kept += '\n';
      CHECK(test::read_text(dir / "model" / "history.jsonl.torn") == kept);
      widen(store, 0.03);  // onto a clean line
    }
    ModelStore again = ModelStore::open(dir / "model", p);
    CHECK(again.history().size() == 3);
    CHECK(again.model().revision == 3);
    CHECK(again.undo_last());
    CHECK(ModelStore::open(dir / "model", p).history().size() == 4);
  }
}

TEST_CASE("a torn history record of a folder another process holds is read around, not cut",
          "[refinement][history]") {
  test::TrashSession trash;
  test::TempDir dir("torn-held");
  const Pipeline& p = trash.session.pipeline();
  save_model(trash.learn(dir / "demos", 3), dir / "model");
  {
    ModelStore store = ModelStore::open(dir / "model", p);
    widen(store, 0.01);
  }
  const fs::path hist = dir / "model" / "history.jsonl";
  std::ofstream(hist, std::ios::app | std::ios::binary) << "{\"revision\": 2, \"fai";
  const std::string torn = test::read_text(hist);
  // Another writer holds the folder (its own open file description).
  const int fd = ::open((dir / "model" / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(::flock(fd, LOCK_EX) == 0);
  const ModelStore store = ModelStore::open(dir / "model", p);
  CHECK(store.history().size() == 1);
  CHECK(test::read_text(hist) == torn);
  CHECK(!fs::exists(dir / "model" / "history.jsonl.torn"));
  ::close(fd);
  // Once it is done, the next opener repairs.
  CHECK(ModelStore::open(dir / "model", p).history().size() == 1);
  CHECK(fs::exists(dir / "model" / "history.jsonl.torn"));
}

TEST_CASE("a history record with a wrong side, revision or bound is refused at its line by name",
          "[refinement][history]") {
  test::TrashSession trash;
  test::TempDir dir("bad-record");
  const Pipeline& p = trash.session.pipeline();
  save_model(trash.learn(dir / "demos", 3), dir / "model");
  {
    ModelStore store = ModelStore::open(dir / "model", p);
    widen(store, 0.01);
  }
  const fs::path hist = dir / "model" / "history.jsonl";
  const std::string good = test::read_text(hist);
  REQUIRE(good.find("\"side\":\"pre\"") != std::string::npos);
  const auto with = [&](const std::string& what, const std::string& instead) {
    std::string line = good;
    REQUIRE(line.find(what) != std::string::npos);
    line.replace(line.find(what), what.size(), instead);
    return line;
  };
  // Each was accepted before (exit 0), or refused as "bad history entry: stod".
  const std::vector<std::pair<std::string, std::string>> cases{
      {with("\"side\":\"pre\"", "\"side\":\"sideways\""), "change side 'sideways'"},
      {with("\"revision\":1", "\"revision\":-5"), "revision -5 is not a revision"},
      {with("\"old\":[\"", "\"old\":[\"abc"), "is not a number"},
      {with("\"old\":[\"", "\"old\":[\"1e400"), "is not a number"}};
  for (const auto& [text, message] : cases) {
    INFO(text);
    std::ofstream(hist, std::ios::binary | std::ios::trunc) << text;
    try {
      ModelStore::open(dir / "model", p);
      FAIL("opened");
    } catch (const InputError& e) {
      const std::string what = e.what();
      CHECK(what.find("history.jsonl:1") != std::string::npos);
      CHECK(what.find(message) != std::string::npos);
      CHECK(what.find("stod") == std::string::npos);
    }
  }
}

TEST_CASE("kill -9 inside the history append of an undo leaves a folder that takes the next one",
          "[refinement][history][crash]") {
  test::TrashSession trash;
  test::TempDir dir("torn-undo");
  const Pipeline& p = trash.session.pipeline();
  save_model(trash.learn(dir / "demos", 3), dir / "model");
  {
    ModelStore store = ModelStore::open(dir / "model", p);
    widen(store, 0.01);
    widen(store, 0.02);
  }
  const fs::path hist = dir / "model" / "history.jsonl";
  const std::string whole = test::read_text(hist);
  const LearnedModel two = load_model(dir / "model", p);
  const std::string undo = "execute " +
                           (test::source_dir() / "pipelines/trash_disposal.yaml").string() +
                           " --model " + (dir / "model").string() + " --undo";
  // Killed half-way through the undo's record (ILBERT_KILL_AT, core/fault.hpp).
  auto r = test::run_cli(undo, "ILBERT_KILL_AT=append:1");
  CHECK(r.exit_code != 0);
  CHECK(test::read_text(hist).size() > whole.size());  // the torn half of the record
  {
    const ModelStore store = ModelStore::open(dir / "model", p);
    CHECK(store.history().size() == 2);  // never confirmed: cut off
    CHECK(store.model().model.actions == two.model.actions);
    CHECK(test::read_text(hist) == whole);
    CHECK(fs::exists(dir / "model" / "history.jsonl.torn"));
  }
  // The undo again, onto a clean line, and the folder opens one change back.
  r = test::run_cli(undo);
  INFO(r.err);
  CHECK(r.exit_code == 0);
  const ModelStore after = ModelStore::open(dir / "model", p);
  CHECK(after.history().size() == 3);
  CHECK(after.model().model.actions.at(0).pre.at(0).range.hi ==
        Approx(two.model.actions.at(0).pre.at(0).range.hi - 0.02));
}
