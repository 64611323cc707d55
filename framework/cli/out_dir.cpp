// --out folders of demos, learn and run: never written over silently, and
// --force removes only what the command itself writes there.
#include <algorithm>
#include <array>
#include <string_view>

#include "cli.hpp"
#include "ilbert/error.hpp"

namespace ilbert::cli {

namespace fs = std::filesystem;

namespace {

// The files of a model folder (save_model, ModelStore) and their temporary
// siblings left by a crash between write and rename (write_file_atomic).
bool model_entry(const fs::directory_entry& e) {
  const std::string name = e.path().filename().string();
  if (e.is_directory()) return name == "extra_demos";  // the teacher's recordings
  static constexpr std::array<std::string_view, 8> kFiles = {
      "conditions.yaml",
      "motions.yaml",
      "bt.xml",
      "bt.dot",
      "bt.svg",
      "history.jsonl",
      "history.jsonl.torn",  // the torn record ModelStore::open cut off
      ".lock"};              // FolderLock
  return std::any_of(kFiles.begin(), kFiles.end(), [&](std::string_view f) {
    return name == f || name.rfind(std::string(f) + ".tmp-", 0) == 0;
  });
}

// A recording folder a demo source wrote (recording.hpp: meta.yaml inside).
bool recording_entry(const fs::directory_entry& e) {
  std::error_code ec;
  return e.is_directory() && fs::exists(e.path() / "meta.yaml", ec);
}

bool all_of_dir(const fs::path& dir, bool (*owned)(const fs::directory_entry&)) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (!owned(e)) return false;
  return !ec;
}

bool owned_by(const fs::directory_entry& e, OutKind kind) {
  switch (kind) {
    case OutKind::Model:
      return model_entry(e);
    case OutKind::Recordings:
      return recording_entry(e);
    case OutKind::Run: {
      const std::string name = e.path().filename().string();
      if (!e.is_directory()) return false;
      if (name == "model") return all_of_dir(e.path(), model_entry);
      if (name == "recordings") return all_of_dir(e.path(), recording_entry);
      return false;
    }
  }
  return false;
}

}  // namespace

namespace {

/// What of `dir` the command would replace; every check of check_out_dir.
std::vector<fs::directory_entry> replaced_entries(const fs::path& dir, OutKind kind, bool force,
                                                  const std::string& command) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return {};
  if (!fs::is_directory(dir, ec))
    throw InputError(SourceLocation{dir.string()}, "--out must be a folder, this is a file");
  std::vector<fs::directory_entry> entries;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != ".lock") entries.push_back(e);  // held by this command (FolderLock)
  if (ec) throw InputError(SourceLocation{dir.string()}, "cannot read the folder: " + ec.message());
  if (entries.empty()) return {};
  if (!force)
    throw InputError(SourceLocation{dir.string()},
                     "--out is not empty (an earlier `ilbert " + command +
                         "`?); pass --force to replace what it wrote, or choose a new folder");
  std::sort(entries.begin(), entries.end());
  for (const auto& e : entries)
    if (!owned_by(e, kind))
      throw InputError(SourceLocation{e.path().string()},
                       "not written by `ilbert " + command +
                           "`: --force removes only what the command writes; nothing was removed");
  return entries;
}

}  // namespace

bool check_out_dir(const fs::path& dir, OutKind kind, bool force, const std::string& command) {
  return !replaced_entries(dir, kind, force, command).empty();
}

void prepare_out_dir(const fs::path& dir, OutKind kind, bool force, const std::string& command) {
  // Everything is checked before anything is removed.
  std::error_code ec;
  for (const auto& e : replaced_entries(dir, kind, force, command)) {
    fs::remove_all(e.path(), ec);
    if (ec) throw InputError(SourceLocation{e.path().string()}, "cannot remove: " + ec.message());
  }
}

}  // namespace ilbert::cli
