// One writer per model folder: an exclusive flock on DIR/.lock, held by
// `learn`, `run`, `execute` and `serve` while they may change the folder.
// Two writers would interleave their history.
#pragma once

#include <filesystem>
#include <string>

namespace ilbert {

class FolderLock {
 public:
  /// Takes the lock on `dir` (created if missing; a file there is an
  /// InputError). DIR/.lock exists only while held, and a folder the lock
  /// created is removed again if nothing was written into it. Without `wait` a held lock
  /// is an EnvironmentError (exit 3) at once, naming the holder's pid and
  /// ending with `hint`; with it, blocks until the holder is done. A lock
  /// file replaced while waiting (the folder was swapped by a web learn) is
  /// locked anew.
  FolderLock(const std::filesystem::path& dir, bool wait,
             const std::string& hint = "try again when it is done, or pass --wait");
  ~FolderLock();
  FolderLock(FolderLock&& other) noexcept;
  FolderLock& operator=(FolderLock&& other) noexcept;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  /// The lock file now lives in `dir` (its folder was swapped there by
  /// exchange_folders).
  void moved_to(const std::filesystem::path& dir);

  /// Whether this process holds the lock of `dir` (through any FolderLock).
  static bool held_here(const std::filesystem::path& dir);

 private:
  void release();
  int fd_ = -1;
  bool created_ = false;  // the lock created the folder: removed again if left empty
  std::string key_;       // the folder, canonical
};

/// Swaps two folders of one file system in one step (renameat2
/// RENAME_EXCHANGE) and fsyncs their parents: a reader or a kill sees either
/// both old or both swapped. Throws EnvironmentError if the file system
/// cannot (nothing is changed then).
void exchange_folders(const std::filesystem::path& a, const std::filesystem::path& b);

}  // namespace ilbert
