#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "cli.hpp"
#include "ilbert/error.hpp"

namespace ilbert::cli {

TerminalProgress::TerminalProgress(const Options& o)
    : enabled_(!o.json && !o.quiet && ::isatty(STDERR_FILENO)) {}

TerminalProgress::~TerminalProgress() {
  if (drawn_) std::fputs("\n", stderr);
}

void TerminalProgress::update(std::string_view what, long done, long total) {
  if (!enabled_ || total <= 0) return;
  const int width = 30;
  const int filled = static_cast<int>(width * std::min(done, total) / total);
  std::string bar(filled, '#');
  bar.resize(width, '.');
  std::fprintf(stderr, "\r  [%s] %ld/%ld %.*s   ", bar.c_str(), done, total,
               static_cast<int>(what.size()), what.data());
  std::fflush(stderr);
  drawn_ = true;
  if (done >= total) {
    std::fputs("\n", stderr);
    drawn_ = false;
  }
}

const CLI::Validator& seed_range() {
  static const CLI::Validator v(
      [](const std::string& s) -> std::string {
        const std::string why = std::string("a seed is an integer from ") + kSeedRange;
        if (s.empty() || s.size() > 19 || s.find_first_not_of("0123456789") != std::string::npos)
          return why + ", got '" + s + "'";
        if (s.size() == 19 && s > "9223372036854775807") return why + ", got '" + s + "'";
        return {};
      },
      std::string("SEED in ") + kSeedRange);
  return v;
}

const CLI::Validator& positive_count() {
  // CLI::PositiveNumber would print its bound, DBL_MAX, in 309 digits.
  static const CLI::Validator v(
      [](const std::string& s) -> std::string {
        const std::string why = "a count is a whole number from 1 to 2147483647";
        if (s.empty() || s.size() > 10 || s.find_first_not_of("0123456789") != std::string::npos ||
            std::stoll(s) < 1 || std::stoll(s) > 2147483647LL)
          return why + ", got '" + s + "'";
        return {};
      },
      "COUNT from 1 to 2147483647");
  return v;
}

FolderLock::FolderLock(const std::filesystem::path& dir, bool wait) : dir_(dir) {
  namespace fs = std::filesystem;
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
  // The lock file is removed when its holder is done (below), so a waiter
  // may end up holding a file no longer at `file`: it then tries again on
  // the one that is.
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
                                 ") is changing this model folder; try again when it is done, "
                                 "or pass --wait");
    }
    struct stat held {
    }, named{};
    if (::fstat(fd_, &held) == 0 && ::stat(file.c_str(), &named) == 0 &&
        held.st_dev == named.st_dev && held.st_ino == named.st_ino)
      break;
    ::close(fd_);
    fd_ = -1;
  }
  const std::string pid = std::to_string(::getpid());  // for a second writer's message
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t written = ::pwrite(fd_, pid.data(), pid.size(), 0);
    (void)written;
  }
}

FolderLock::~FolderLock() {
  if (fd_ < 0) return;
  // Removed while still held (a waiter checks it holds the file at the
  // path): a command refused or failed leaves no .lock behind, and the
  // folder it created for nothing is removed too.
  std::error_code ec;
  std::filesystem::remove(dir_ / ".lock", ec);
  if (created_ && std::filesystem::is_empty(dir_, ec)) std::filesystem::remove(dir_, ec);
  ::close(fd_);  // releases the lock
}

std::unique_ptr<PluginRegistry> load_registry(const Options& o, bool report_errors) {
  auto reg = PluginRegistry::discover();
  if (report_errors && !o.quiet)
    for (const auto& e : reg->errors()) std::cerr << "warning: plugin " << e.str() << "\n";
  return reg;
}

void emit(const Options& o, const nlohmann::json& summary, const std::string& human) {
  if (o.json)
    std::cout << summary.dump() << std::endl;
  else if (!human.empty())
    std::cout << human << (human.back() == '\n' ? "" : "\n");
}

CLI::App* eval_command(CLI::App& app) {
  auto found = app.get_subcommands([](CLI::App* s) { return s->get_name() == "eval"; });
  if (!found.empty()) return found.front();
  auto* eval = app.add_subcommand("eval", "Reproduce the paper's evaluations");
  eval->require_subcommand(1);
  return eval;
}

}  // namespace ilbert::cli
