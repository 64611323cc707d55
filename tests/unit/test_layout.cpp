// The layout's arrows (docs/architecture.md): nothing under framework/ (the
// kernel, its libraries, the web server and the CLI) includes or links a file
// or target of plugins/; the CLI loads plugins by name only.
#include <catch2/catch.hpp>
#include <regex>
#include <set>

#include "support/test_util.hpp"

namespace fs = std::filesystem;

namespace {

bool source_file(const fs::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".cpp" || ext == ".hpp" || ext == ".h" || ext == ".in" ||
         p.filename() == "CMakeLists.txt" || ext == ".cmake";
}

/// "file:line: text" of every line under `dir` that `bad` matches.
std::vector<std::string> offending_lines(const fs::path& dir, const std::regex& bad) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || !source_file(e.path())) continue;
    const std::string text = ilbert::test::read_text(e.path());
    std::size_t start = 0;
    for (int line = 1; start < text.size(); ++line) {
      std::size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      const std::string l = text.substr(start, end - start);
      if (std::regex_search(l, bad))
        out.push_back(fs::relative(e.path(), ilbert::test::source_dir()).string() + ":" +
                      std::to_string(line) + ": " + l);
      start = end + 1;
    }
  }
  return out;
}

}  // namespace

TEST_CASE("nothing under framework/ includes or links a plugin", "[layout]") {
  const fs::path root = ilbert::test::source_dir();
  // Every plugin folder's name is an include prefix its headers go by
  // ("net_backend/client.hpp"), and every target it defines a link name.
  std::set<std::string> folders;
  for (const auto& e : fs::directory_iterator(root / "plugins"))
    if (e.is_directory()) folders.insert(e.path().filename().string());
  REQUIRE(folders.count("net_backend") == 1);
  std::string names;
  for (const auto& f : folders) names += (names.empty() ? "" : "|") + f;
  const std::regex include("^\\s*#\\s*include\\s*[\"<](\\.\\./)*(plugins/|(" + names + ")/)");
  // In the build files, outside comments.
  const std::regex cmake("^[^#]*(plugins/|\\b(" + names + ")(_core)?\\b)");
  std::vector<std::string> found = offending_lines(root / "framework", include);
  for (const auto& l : offending_lines(root / "framework", cmake))
    if (l.find("CMakeLists.txt:") != std::string::npos || l.find(".cmake:") != std::string::npos)
      found.push_back(l);
  INFO([&] {
    std::string s;
    for (const auto& l : found) s += l + "\n";
    return s;
  }());
  CHECK(found.empty());
  // The check itself: it sees the include the CLI once had.
  const ilbert::test::TempDir dir("layout-probe");
  const fs::path probe = dir / "probe";
  fs::create_directories(probe);
  ilbert::test::write_text(probe / "x.cpp", "#include \"net_backend/robot_server.hpp\"\n");
  CHECK(offending_lines(probe, include).size() == 1);
}

TEST_CASE("no plugin's build reaches into the CLI", "[layout]") {
  const std::regex cli("^[^#]*ilbert_cli\\b");
  const std::vector<std::string> found =
      offending_lines(ilbert::test::source_dir() / "plugins", cli);
  INFO((found.empty() ? std::string() : found.front()));
  CHECK(found.empty());
}
