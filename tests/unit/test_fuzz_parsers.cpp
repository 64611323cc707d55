// Mutation fuzzing of every parser a user's file reaches: pipeline YAML,
// world files, recordings (meta.yaml, poses.csv, labels.csv), model folders
// (conditions.yaml, bt.xml, history.jsonl) and landmark CSVs. Each valid file
// is cut, has bytes flipped, lines dropped, doubled or swapped, numbers
// replaced by junk; the parser must then either accept it or throw
// InputError. Anything else (another exception, a crash) fails the suite.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include "aruco_rgbd/recording_frames.hpp"
#include "ilbert/bt_export.hpp"
#include "ilbert/error.hpp"
#include "ilbert/files.hpp"
#include "ilbert/recording.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/session.hpp"
#include "ilbert/world.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

/// One random mutation of `text`.
std::string mutate(const std::string& text, std::mt19937_64& rng) {
  auto pick = [&](std::size_t n) {
    return n ? std::uniform_int_distribution<std::size_t>(0, n - 1)(rng) : 0;
  };
  static const char* junk[] = {"nan", "-1e308",   "1e999", "",   "[",   "]",   "{",
                               "}",   ":",        "- ",    "\t", "\"",  "'",   "&a",
                               "*a",  "!!binary", "~",     "0x", ",,,", "\xff"};
  std::string s = text;
  std::vector<std::string> lines = lines_of(text);
  switch (pick(7)) {
    case 0:  // truncate
      s.resize(pick(s.size() + 1));
      return s;
    case 1:  // flip bytes
      for (int k = 0; k < 3 && !s.empty(); ++k) s[pick(s.size())] = static_cast<char>(pick(256));
      return s;
    case 2:  // drop a line
      if (!lines.empty()) lines.erase(lines.begin() + static_cast<long>(pick(lines.size())));
      return join(lines);
    case 3:  // double a line
      if (!lines.empty()) {
        const std::size_t i = pick(lines.size());
        lines.insert(lines.begin() + static_cast<long>(i), lines[i]);
      }
      return join(lines);
    case 4:  // swap two lines
      if (lines.size() > 1) std::swap(lines[pick(lines.size())], lines[pick(lines.size())]);
      return join(lines);
    case 5: {  // a number replaced by junk
      std::vector<std::size_t> digits;
      for (std::size_t i = 0; i < s.size(); ++i)
        if (std::isdigit(static_cast<unsigned char>(s[i]))) digits.push_back(i);
      if (!digits.empty()) s.replace(digits[pick(digits.size())], 1, junk[pick(std::size(junk))]);
      return s;
    }
    default:  // junk inserted anywhere
      s.insert(pick(s.size() + 1), junk[pick(std::size(junk))]);
      return s;
  }
}

/// Writes `rounds` mutations of `original` to `file` and runs `parse` on
/// each: it may succeed or throw InputError, nothing else.
void fuzz(const fs::path& file, const std::string& original, int rounds, std::uint64_t seed,
          const std::function<void()>& parse) {
  std::mt19937_64 rng(seed);
  int rejected = 0;
  for (int k = 0; k < rounds; ++k) {
    std::string text = original;
    const int n = 1 + static_cast<int>(rng() % 3);
    for (int m = 0; m < n; ++m) text = mutate(text, rng);
    test::write_text(file, text);
    try {
      parse();
    } catch (const InputError& e) {
      ++rejected;
      // One line per error, each naming the file or its folder (a recording's
      // or model's files are checked against each other).
      const std::string what = e.what();
      INFO(what);
      for (const auto& line : lines_of(what))
        CHECK((line.find(file.filename().string()) != std::string::npos ||
               line.find(file.parent_path().string()) != std::string::npos));
    } catch (const std::exception& e) {
      if (const char* dump = std::getenv("ILBERT_FUZZ_DUMP"))  // keep the input to debug it
        test::write_text(fs::path(dump) / (file.filename().string() + "." + std::to_string(k)),
                         text);
      FAIL_CHECK(file.filename().string() << " round " << k << ": " << typeid(e).name() << ": "
                                          << e.what() << "\n--- input ---\n"
                                          << text);
    }
  }
  test::write_text(file, original);
  CHECK(rejected > 0);  // the mutations really produced bad input
}

}  // namespace

TEST_CASE("fuzz: pipeline and world files give InputError or load", "[fuzz]") {
  test::TempDir dir("fuzz-pipeline");
  const fs::path src = test::source_dir() / "pipelines";
  fs::create_directories(dir / "worlds");
  fs::copy_file(src / "worlds/tabletop_trash.yaml", dir / "worlds/tabletop_trash.yaml");
  const std::string pipeline = read(src / "trash_disposal.yaml");
  auto registry = PluginRegistry::discover();
  fuzz(dir / "trash_disposal.yaml", pipeline, 1000, 1,
       [&] { (void)load_pipeline(dir / "trash_disposal.yaml", registry.get()); });
  const std::string world = read(src / "worlds/tabletop_trash.yaml");
  fuzz(dir / "worlds/tabletop_trash.yaml", world, 1000, 2,
       [&] { (void)World::load(dir / "worlds/tabletop_trash.yaml"); });
}

TEST_CASE("fuzz: recordings give InputError or load", "[fuzz]") {
  test::TempDir dir("fuzz-recording");
  test::TrashSession trash;
  Session& session = trash.session;
  DemoRequest req;
  req.out_dir = dir / "recs";
  req.demos_per_participant = 1;
  req.seed = 3;
  const fs::path rec = session.make_demos(req).front();
  for (const char* name : {"meta.yaml", "poses.csv", "labels.csv"}) {
    const std::string original = read(rec / name);
    fuzz(rec / name, original, name == std::string("poses.csv") ? 60 : 200, 3,
         [&] { (void)session.prepare(Recording::load(rec)); });
  }
}

TEST_CASE("fuzz: model folders give InputError or load", "[fuzz]") {
  test::TempDir dir("fuzz-model");
  test::TrashSession trash;
  Session& session = trash.session;
  LearnedModel m = trash.learn(dir / "recs", 4);
  save_model(m, dir / "model");
  for (const char* name : {"conditions.yaml", "bt.xml"})
    fuzz(dir / "model" / name, read(dir / "model" / name), 200, 5,
         [&] { (void)load_model(dir / "model", session.pipeline()); });
  // A refined model's history.jsonl, replayed by ModelStore::open.
  {
    ModelStore store = ModelStore::open(dir / "model", session.pipeline());
    auto teacher = session.make_teacher("", "trash_outside_area");
    Refiner refiner(session, store, *teacher);
    ExecuteOptions eo;
    eo.scenario = "trash_outside_area";
    eo.seed = 4;
    REQUIRE_FALSE(refiner.execute(eo).records.empty());
  }
  // Replayed only when newer than the model files: keep them one step behind.
  fs::copy(dir / "model", dir / "refined", fs::copy_options::recursive);
  const std::string history = read(dir / "refined" / "history.jsonl");
  save_model(m, dir / "behind");
  fuzz(dir / "behind" / "history.jsonl", history, 300, 8,
       [&] { (void)ModelStore::open(dir / "behind", session.pipeline()); });
  const std::string xml = read(dir / "model" / "bt.xml");
  fuzz(dir / "tree.xml", xml, 200, 6,
       [&] { (void)from_btcpp_xml(read(dir / "tree.xml"), "tree.xml"); });
}

TEST_CASE("fuzz: hand landmark files give InputError or load", "[fuzz]") {
  test::TempDir dir("fuzz-landmarks");
  const std::string csv =
      "frame,landmark,x,y,z\n0,WRIST,0.1,0.2,0.7\n0,THUMB_TIP,0.12,0.21,0.69\n1,WRIST,0.1,0.2,"
      "0.71\n1,INDEX_FINGER_TIP,0.13,0.19,0.7\n";
  fuzz(dir / "hand.csv", csv, 1000, 7, [&] { (void)rgbd::read_landmark_csv(dir / "hand.csv"); });
}
