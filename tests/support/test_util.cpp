#include "support/test_util.hpp"

#include "ilbert/bt_export.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

namespace ilbert::test {

namespace fs = std::filesystem;

namespace {

/// CPU time of this process's reaped children (the shell std::system runs
/// and, through it, the command).
double children_cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_CHILDREN, &u);
  auto seconds = [](const timeval& t) { return t.tv_sec + t.tv_usec / 1e6; };
  return seconds(u.ru_utime) + seconds(u.ru_stime);
}

}  // namespace

TempDir::TempDir(const std::string& tag) {
  static std::mt19937_64 rng{std::random_device{}()};
  path_ = fs::temp_directory_path() / ("ilbert-test-" + tag + "-" + std::to_string(::getpid()) +
                                       "-" + std::to_string(rng() % 1000000));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CommandResult run_cli(const std::string& args, const std::string& env) {
  TempDir tmp("cli");
  const std::string cmd = env + " " + ILBERT_CLI + " " + args + " >" + (tmp / "out").string() +
                          " 2>" + (tmp / "err").string() + " </dev/null";
  const double before = children_cpu_seconds();
  int rc = std::system(cmd.c_str());
  CommandResult r;
  r.cpu_seconds = children_cpu_seconds() - before;
  r.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = read_text(tmp / "out");
  r.err = read_text(tmp / "err");
  return r;
}

void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

fs::path source_dir() { return ILBERT_SOURCE_DIR; }

std::string tree_shape(const BehaviorTree& t, NodeId id, bool action_index) {
  const BtNode& n = t.node(id);
  std::string s = std::string(node_kind_name(n.kind)) + ":" + n.name;
  if (n.param) s += "#" + std::to_string(n.param);
  if (n.kind == NodeKind::RangeCondition)
    s += "(" + n.feature + " " + format_double(n.condition.range.lo) + " " +
         format_double(n.condition.range.hi) + ")";
  if (n.kind == NodeKind::Action)
    s += "(" + n.action_name + (action_index ? "#" + std::to_string(n.action) : "") + ")";
  for (NodeId c : n.children)
    s += (c == n.children.front() ? "[" : ",") + tree_shape(t, c, action_index);
  if (!n.children.empty()) s += "]";
  return s;
}

}  // namespace ilbert::test
