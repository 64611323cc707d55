#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <yaml-cpp/depthguard.h>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "core/fault.hpp"
#include "ilbert/error.hpp"
#include "ilbert/files.hpp"

namespace ilbert {

namespace fs = std::filesystem;

void fault_point(const char* point) {
  static const std::string armed = [] {
    const char* v = std::getenv("ILBERT_KILL_AT");
    return std::string(v ? v : "");
  }();
  if (armed.empty()) return;
  static int passed = 0;
  const auto colon = armed.rfind(':');
  if (armed.compare(0, colon, point) != 0) return;
  if (++passed == std::atoi(armed.c_str() + colon + 1)) ::raise(SIGKILL);
}

namespace {

/// errno values that are the machine's fault, not the file's content.
bool environment_errno(int e) {
  switch (e) {
    case ENOSPC:
    case EDQUOT:
    case EFBIG:
    case EIO:
    case EROFS:
    case EACCES:
    case EPERM:
    case EMFILE:
    case ENFILE:
    case ENOMEM:
      return true;
    default:
      return false;
  }
}

[[noreturn]] void fail(const fs::path& path, const std::string& what) {
  const int e = errno;
  const std::string message = what + ": " + std::strerror(e);
  if (environment_errno(e)) throw EnvironmentError(SourceLocation{path.string()}, message);
  throw InputError(SourceLocation{path.string()}, message);
}

void write_all(int fd, std::string_view content, const fs::path& path) {
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(path, "cannot write");
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
}

void fsync_dir(const fs::path& dir) {
  int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

std::vector<fs::path>& write_roots() {
  static std::vector<fs::path> roots;
  return roots;
}

/// `path` with `..` and every symlink of its existing part resolved.
fs::path resolved(const fs::path& path) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? fs::absolute(path).lexically_normal() : r;
}

bool inside(const fs::path& path, const fs::path& root) {
  auto p = path.begin();
  for (auto r = root.begin(); r != root.end() && !r->empty(); ++r, ++p)  // empty: a trailing '/'
    if (p == path.end() || *p != *r) return false;
  return true;
}

}  // namespace

void confine_writes(const std::vector<fs::path>& roots) {
  write_roots().clear();
  for (const auto& r : roots) write_roots().push_back(resolved(r));
}

void sweep_stale_temporaries(const fs::path& dir) {
  static const std::regex kTemporary(R"(.*\.tmp-([0-9]+)-[0-9]+)");
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (!std::regex_match(name, m, kTemporary)) continue;
    const long pid = std::stol(m[1].str());
    // Another live process may be writing it; a dead one never renames it.
    if (pid != ::getpid() && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH)
      fs::remove(e.path(), ec);
  }
}

void check_write_target(const fs::path& path) {
  if (write_roots().empty()) return;
  const fs::path p = resolved(path);
  for (const auto& r : write_roots())
    if (inside(p, r)) return;
  std::string allowed;
  for (const auto& r : write_roots()) allowed += (allowed.empty() ? "" : ", ") + r.string();
  throw InputError(SourceLocation{path.string()},
                   "refusing to write outside the command's output folder (" + allowed + ")");
}

void write_file_atomic(const fs::path& path, std::string_view content) {
  check_write_target(path);
  const fs::path dir = path.parent_path();
  std::error_code ec;
  if (!dir.empty()) fs::create_directories(dir, ec);
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  const fs::path tmp =
      path.string() + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(rng() % 1000000);
  sweep_stale_temporaries(dir.empty() ? fs::path(".") : dir);
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(tmp, "cannot create");
  try {  // a failed write (full disk) leaves no temporary behind
    write_all(fd, content, tmp);
    fault_point("atomic-write");
    if (::fsync(fd) != 0) fail(tmp, "cannot fsync");
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    fail(path, "cannot rename into place");
  }
  fsync_dir(dir);
}

void append_line_durable(const fs::path& path, std::string_view line) {
  check_write_target(path);
  std::error_code ec;
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path(), ec);
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) fail(path, "cannot open for append");
  std::string buf(line);
  buf.push_back('\n');
  struct stat st {};
  const off_t before = ::fstat(fd, &st) == 0 ? st.st_size : -1;
  try {
    const std::string_view all(buf);
    write_all(fd, all.substr(0, all.size() / 2), path);
    fault_point("append");
    write_all(fd, all.substr(all.size() / 2), path);
    if (::fsync(fd) != 0) fail(path, "cannot fsync");
  } catch (...) {
    // Whole or not at all: a record cut by a full disk is taken back, so a
    // later append cannot leave a torn line between good ones.
    if (before >= 0 && ::ftruncate(fd, before) == 0) ::fsync(fd);
    ::close(fd);
    throw;
  }
  ::close(fd);
}

void require_regular_file(const fs::path& path) {
  struct stat st {};
  const SourceLocation where{path.string()};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) throw InputError(where, "no such file");
    if (errno == ELOOP) throw InputError(where, "symlink loop");
    fail(path, "cannot read");
  }
  if (S_ISDIR(st.st_mode)) throw InputError(where, "is a directory, expected a file");
  if (!S_ISREG(st.st_mode))
    throw InputError(where, std::string("is a ") +
                                (S_ISFIFO(st.st_mode) ? "FIFO" : "special file") +
                                ", expected a regular file");
  if (static_cast<std::uintmax_t>(st.st_size) > kMaxReadBytes)
    throw InputError(where, "larger than " + std::to_string(kMaxReadBytes >> 20) + " MiB");
}

std::string read_file(const fs::path& path) {
  require_regular_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace {

SourceLocation mark_of(const YAML::Node& node, const fs::path& path) {
  return SourceLocation{path.string(), node.Mark().line + 1, node.Mark().column + 1};
}

/// YAML forbids a key twice in one map; yaml-cpp keeps both, and which one a
/// reader sees would depend on how it looks. An error at the second one.
/// The walk also bounds the document as every reader will see it, aliases
/// expanded: nested anchors ("billion laughs") expand exponentially, and a
/// deep nesting would overflow the stack of the recursive readers after it.
void check_document(const YAML::Node& node, const fs::path& path, int depth, long& nodes) {
  if (++nodes > kMaxYamlNodes)
    throw InputError(mark_of(node, path), "more than " + std::to_string(kMaxYamlNodes) +
                                              " nodes with aliases expanded (an alias bomb?)");
  if (depth > kMaxYamlDepth)
    throw InputError(mark_of(node, path), "nested deeper than " + std::to_string(kMaxYamlDepth) +
                                              " levels (the nesting limit of a YAML document)");
  if (node.IsMap()) {
    std::set<std::string> seen;
    for (const auto& kv : node) {
      if (kv.first.IsScalar() && !seen.insert(kv.first.Scalar()).second)
        throw InputError(mark_of(kv.first, path), "duplicate key '" + kv.first.Scalar() + "'");
      check_document(kv.second, path, depth + 1, nodes);
    }
  } else if (node.IsSequence()) {
    for (const auto& item : node) check_document(item, path, depth + 1, nodes);
  }
}

}  // namespace

YAML::Node load_yaml_file(const fs::path& path) {
  const std::string text = read_file(path);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {  // yaml-cpp's own guard says only "bad file"
    throw InputError(SourceLocation{path.string(), e.mark.line + 1, e.mark.column + 1},
                     "nested deeper than " + std::to_string(kMaxYamlDepth) +
                         " levels (the nesting limit of a YAML document)");
  } catch (const YAML::Exception& e) {
    throw InputError(SourceLocation{path.string(), e.mark.line + 1, e.mark.column + 1},
                     "YAML syntax error: " + e.msg);
  }
  long nodes = 0;
  check_document(root, path, 0, nodes);
  return root;
}

}  // namespace ilbert
