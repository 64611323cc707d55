#include <unistd.h>

#include <cstdlib>

#include "kit.hpp"

namespace ilbert::conformance {

namespace fs = std::filesystem;

void load_kit() {
  auto& c = config();
  // The registry of the built-in plugins; the plugin under test is loaded
  // explicitly (it may be out of tree), unless it is one of them.
  c.registry = PluginRegistry::discover();
  size_t before = c.registry->plugins().size();
  std::error_code ec;
  bool already = false;
  for (const auto& p : c.registry->plugins())
    if (fs::equivalent(p.library, c.plugin, ec)) {
      already = true;
      c.name = p.name;
      c.kind = p.kind;
    }
  if (!already) {
    if (!c.registry->load(c.plugin)) {
      c.error = c.registry->errors().back().str();
      return;
    }
    if (c.registry->plugins().size() == before) {
      c.error = c.plugin + ": no plugin loaded";
      return;
    }
    c.name = c.registry->plugins().back().name;
    c.kind = c.registry->plugins().back().kind;
  }
  try {
    c.loaded = std::make_unique<Pipeline>(load_pipeline(c.pipeline, c.registry.get()));
  } catch (const InputError& e) {
    c.error = std::string("fixture pipeline: ") + e.what();
  }
}

fs::path temp_dir(const std::string& tag) {
  static std::vector<fs::path> made;
  static struct Cleanup {
    ~Cleanup() {
      std::error_code ec;
      for (const auto& d : made) fs::remove_all(d, ec);
    }
  } cleanup;
  fs::path d =
      fs::temp_directory_path() /
      ("ilbert-conf-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(made.size()));
  fs::create_directories(d);
  made.push_back(d);
  return d;
}

}  // namespace ilbert::conformance
