// One writer per model folder: an exclusive flock on DIR/.lock, held by
// `learn`, `run`, `execute` and `serve` while they may change the folder.
// Two writers would interleave their history.
#pragma once

#include <filesystem>
#include <functional>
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

/// The staging folder beside `dir` where this process writes the contents
/// replacing it: `.NAME.learn-PID`, on the same file system (through a link
/// to `dir`, beside its target).
std::filesystem::path staging_folder(const std::filesystem::path& dir);

/// Removes the staging folders a killed process left beside `dir`. Call it
/// holding `dir`'s lock: no other process is writing one then.
void sweep_staging(const std::filesystem::path& dir);

/// Replaces the contents of `dir`, whose lock `lock` holds, in one step:
/// `fill` writes the new contents into staging_folder(dir) (locked too), the
/// two folders are swapped (exchange_folders), `lock` moves to the new
/// folder's lock file and the old contents are removed. A kill at any point
/// leaves the old contents or the new ones, never a mix or neither (fault
/// points `learn-staged`, `learn-swapped`). A failure before the swap
/// removes the staging folder and leaves `dir` as it was: a filesystem_error
/// becomes an EnvironmentError naming the staging folder.
void replace_folder(const std::filesystem::path& dir, FolderLock& lock,
                    const std::function<void(const std::filesystem::path& staging)>& fill);

}  // namespace ilbert
