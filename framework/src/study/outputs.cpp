// What `eval study` writes into its --out folder, shared by eval study and
// eval merge (which writes the same outputs) and read back by eval merge and
// eval tasks (ilbert/study.hpp).
#include "ilbert/study.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "ilbert/error.hpp"
#include "ilbert/files.hpp"

namespace ilbert {

namespace fs = std::filesystem;

namespace {

// What `eval study` writes into --out; --force removes these and nothing else.
// (with --seeds: seeds.md and a folder seed_S of these per seed).
const std::vector<std::string> kOutputs = {
    "results.md", "results.json", "figure7a.svg", "table4.svg", "figure10.svg", "work", "seeds.md"};

bool study_output(const std::string& name) {
  if (std::find(kOutputs.begin(), kOutputs.end(), name) != kOutputs.end()) return true;
  return name.size() > 5 && name.rfind("seed_", 0) == 0 &&
         name.find_first_not_of("0123456789", 5) == std::string::npos;
}

}  // namespace

void prepare_study_out(const fs::path& dir, bool force) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec))
    throw InputError(SourceLocation{dir.string()}, "--out must be a folder, this is a file");
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir, ec)) entries.push_back(e.path());
  if (entries.empty()) return;
  if (!force)
    throw InputError(SourceLocation{dir.string()},
                     "--out is not empty (an earlier `ilbert eval study`?); pass --force to "
                     "replace what it wrote, or choose a new folder");
  std::sort(entries.begin(), entries.end());
  for (const auto& e : entries)
    if (!study_output(e.filename().string()))
      throw InputError(SourceLocation{e.string()},
                       "not written by `ilbert eval study`: --force removes only what it writes; "
                       "nothing was removed");
  for (const auto& e : entries) fs::remove_all(e);
}

void write_study_outputs(const StudyResults& r, const fs::path& out) {
  fs::create_directories(out);
  write_file_atomic(out / "results.json", study_results_json(r));
  write_file_atomic(out / "results.md", study_markdown(r));
  write_file_atomic(out / "figure7a.svg", figure7a_svg(r));
  write_file_atomic(out / "table4.svg", table4_svg(r));
  write_file_atomic(out / "figure10.svg", figure10_svg(r));
}

StudyResults read_study_results(const fs::path& dir) {
  const fs::path file = dir / "results.json";
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(SourceLocation{file.string()}, "cannot read (no results.json here?)");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_study_results(s.str(), file.string());
}

}  // namespace ilbert
