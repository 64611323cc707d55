#include "ilbert/folder_lock.hpp"

#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <mutex>
#include <optional>
#include <set>
#include <vector>

#include "fault.hpp"
#include "ilbert/error.hpp"

namespace ilbert {

namespace fs = std::filesystem;

namespace {

std::mutex g_mu;
std::multiset<std::string> g_held;  // folders this process holds (canonical)

std::string folder_key(const fs::path& dir) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(dir, ec);
  return (ec ? dir : c).lexically_normal().string();
}

void fsync_path(const fs::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

FolderLock::FolderLock(const fs::path& dir, bool wait, const std::string& hint) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(SourceLocation{dir.string()}, "not a folder: a file is in the way");
  if (!fs::exists(dir, ec)) {
    created_ = fs::create_directories(dir, ec);
    if (ec == std::errc::not_a_directory || ec == std::errc::file_exists)
      throw InputError(SourceLocation{dir.string()},
                       "cannot be a folder: a file is in the way (" + ec.message() + ")");
    if (ec)
      throw EnvironmentError(SourceLocation{dir.string()},
                             "cannot create the folder: " + ec.message());
  }
  const fs::path file = dir / ".lock";
  for (;;) {
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw EnvironmentError(
          SourceLocation{file.string()},
          std::string("cannot open the model folder's lock: ") + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | (wait ? 0 : LOCK_NB)) != 0) {
      char holder[32] = {};
      const ssize_t n = ::pread(fd_, holder, sizeof holder - 1, 0);
      ::close(fd_);
      fd_ = -1;
      throw EnvironmentError(SourceLocation{dir.string()},
                             "another ilbert (pid " + std::string(n > 0 ? holder : "?") +
                                 ") is changing this model folder; " + hint);
    }
    // Still the folder's lock file? A web learn swaps the whole folder in,
    // with a lock file of its own: the one waited on may be gone.
    struct stat held {
    }, now{};
    if (::fstat(fd_, &held) == 0 && ::stat(file.c_str(), &now) == 0 && held.st_dev == now.st_dev &&
        held.st_ino == now.st_ino)
      break;
    ::close(fd_);
    fd_ = -1;
  }
  const std::string pid = std::to_string(::getpid());  // for a second writer's message
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t written = ::pwrite(fd_, pid.data(), pid.size(), 0);
    (void)written;
  }
  key_ = folder_key(dir);
  std::lock_guard lock(g_mu);
  g_held.insert(key_);
}

FolderLock::~FolderLock() { release(); }

void FolderLock::release() {
  if (fd_ < 0) return;
  // Removed while still held (a waiter checks it holds the file at the
  // path): a command refused or failed leaves no .lock behind, and a folder
  // the lock created for nothing is removed too.
  std::error_code ec;
  const fs::path dir(key_);
  fs::remove(dir / ".lock", ec);
  if (created_ && fs::is_empty(dir, ec)) fs::remove(dir, ec);
  ::close(fd_);  // releases the lock
  fd_ = -1;
  std::lock_guard lock(g_mu);
  auto it = g_held.find(key_);
  if (it != g_held.end()) g_held.erase(it);
}

FolderLock::FolderLock(FolderLock&& other) noexcept
    : fd_(other.fd_), created_(other.created_), key_(std::move(other.key_)) {
  other.fd_ = -1;
}

FolderLock& FolderLock::operator=(FolderLock&& other) noexcept {
  if (this != &other) {
    release();
    fd_ = other.fd_;
    created_ = other.created_;
    key_ = std::move(other.key_);
    other.fd_ = -1;
  }
  return *this;
}

void FolderLock::moved_to(const fs::path& dir) {
  const std::string key = folder_key(dir);
  std::lock_guard lock(g_mu);
  auto it = g_held.find(key_);
  if (it != g_held.end()) g_held.erase(it);
  key_ = key;
  g_held.insert(key_);
}

bool FolderLock::held_here(const fs::path& dir) {
  const std::string key = folder_key(dir);
  std::lock_guard lock(g_mu);
  return g_held.count(key) > 0;
}

void exchange_folders(const fs::path& a, const fs::path& b) {
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) != 0)
    throw EnvironmentError(SourceLocation{b.string()},
                           std::string("cannot swap in the new folder (") + std::strerror(errno) +
                               "); nothing was changed");
  fsync_path(a.parent_path());
  if (b.parent_path() != a.parent_path()) fsync_path(b.parent_path());
}

fs::path staging_folder(const fs::path& dir) {
  // Beside the folder itself, not beside a link to it: one file system.
  // The folder need not exist yet (a command confines its writes first).
  const fs::path real = fs::weakly_canonical(fs::absolute(dir)).lexically_normal();
  return real.parent_path() /
         ("." + real.filename().string() + ".learn-" + std::to_string(::getpid()));
}

void sweep_staging(const fs::path& dir) {
  const fs::path mine = staging_folder(dir);
  const std::string name = mine.filename().string();
  const std::string prefix = name.substr(0, name.rfind('-') + 1);
  std::error_code ec;
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(mine.parent_path(), ec))
    if (e.path().filename().string().rfind(prefix, 0) == 0) stale.push_back(e.path());
  for (const auto& p : stale) fs::remove_all(p, ec);
}

void replace_folder(const fs::path& dir, FolderLock& lock,
                    const std::function<void(const fs::path& staging)>& fill) {
  const fs::path staging = staging_folder(dir);
  std::error_code ec;
  fs::remove_all(staging, ec);
  std::optional<FolderLock> staged;
  try {
    staged.emplace(staging, false);
    fill(staging);
  } catch (const fs::filesystem_error& e) {
    staged.reset();
    fs::remove_all(staging, ec);
    throw EnvironmentError(SourceLocation{staging.string()},
                           std::string("cannot prepare the new model folder: ") +
                               e.code().message() + "; nothing was changed");
  } catch (...) {
    staged.reset();
    fs::remove_all(staging, ec);
    throw;
  }
  fault_point("learn-staged");
  try {
    exchange_folders(staging, fs::canonical(dir));
  } catch (...) {  // the old contents stay as they were
    staged.reset();
    fs::remove_all(staging, ec);
    throw;
  }
  staged->moved_to(dir);
  lock.moved_to(staging);
  std::swap(lock, *staged);  // `lock` is the new folder's; the old one goes with its folder
  staged.reset();
  fault_point("learn-swapped");
  fs::remove_all(staging, ec);
}

}  // namespace ilbert
