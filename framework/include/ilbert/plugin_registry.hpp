// Finding, loading and instantiating plugins (pluginlib-style, on dlopen).
//
// A registry scans directories for `*.so`, opens each with RTLD_LOCAL, reads
// its manifest and keeps the library open for as long as any registry or
// plugin instance refers to it. Every failure is recorded as one LoadError
// naming the file and the reason; one bad library never stops the others.
#pragma once

#include <yaml-cpp/yaml.h>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ilbert/error.hpp"
#include "ilbert/plugin.hpp"
#include "ilbert/schema.hpp"

namespace ilbert {

struct PluginInfo {
  std::string name;
  PluginKind kind = PluginKind::Extractor;
  std::string version;
  std::filesystem::path library;
  std::string params_schema;  // JSON text
  // The values the plugin starts from with no params, as JSON; empty when
  // the plugin registered a schema text instead of a declaration.
  std::string params_defaults;
};

/// docs/plugin-params.md: a table of every plugin's params, from their schemas.
std::string params_reference(const std::vector<PluginInfo>& plugins);
/// Where the schema's defaults and the plugin's struct defaults differ (or
/// the plugin has no params declaration), one line each; empty if they agree.
std::vector<std::string> params_disagreements(const PluginInfo& plugin);

struct LoadError {
  std::filesystem::path library;
  std::string reason;
  std::string str() const { return library.string() + ": " + reason; }
};

class Library;  // an open shared library; closed when the last user goes

/// Owns a plugin instance and keeps its library loaded until it is destroyed.
struct PluginDeleter {
  std::shared_ptr<Library> library;
  void (*destroy)(Plugin*) = nullptr;
  void operator()(Plugin* p) const;
};

template <class T>
using PluginPtr = std::unique_ptr<T, PluginDeleter>;

class PluginRegistry {
 public:
  PluginRegistry();
  ~PluginRegistry();
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;

  /// $ILBERT_PLUGIN_PATH (':'-separated), then the plugin folder beside the
  /// kernel library (build tree: build/lib/ilbert/plugins; installed:
  /// PREFIX/lib/ilbert/plugins), else the configured install prefix's.
  static std::vector<std::filesystem::path> default_search_path();

  /// A registry that has scanned default_search_path().
  static std::unique_ptr<PluginRegistry> discover();

  /// Loads every `*.so` in `dir` (not recursive), in name order. A missing
  /// directory is skipped silently only if it came from the defaults.
  void scan(const std::filesystem::path& dir);
  /// Loads one library. Returns false (and records a LoadError) on failure.
  bool load(const std::filesystem::path& library);

  const std::vector<PluginInfo>& plugins() const { return plugins_; }
  const std::vector<LoadError>& errors() const { return errors_; }
  const PluginInfo* find(const std::string& name) const;
  /// "a, b, c": the registered names of `kind`, for "unknown plugin" errors.
  std::string names_of(PluginKind kind) const;

  /// Every problem with `params` for plugin `name` (unknown keys, wrong
  /// types ...), located in `file`; messages start with `path` (e.g.
  /// "stages.learner.params"). Empty if fine.
  std::vector<InputError> check_params(const std::string& name, const YAML::Node& params,
                                       const std::string& file,
                                       const std::string& path = "params") const;

  /// Validates params, fills schema defaults, constructs and configures.
  /// Throws InputError: unknown name (listing the known ones), wrong kind,
  /// invalid params, or a constructor/configure that threw.
  template <class T>
  PluginPtr<T> create(const std::string& name, const YAML::Node& params,
                      const PluginContext& context) const {
    auto p = create_plugin(name, T::kKind, params, context);
    auto deleter = p.get_deleter();
    // The manifest's kind comes from Class::kKind (ILBERT_REGISTER_PLUGIN), so a
    // plugin of kind T::kKind derives from T.
    return PluginPtr<T>(static_cast<T*>(p.release()), deleter);
  }

  PluginPtr<Plugin> create_plugin(const std::string& name, PluginKind kind,
                                  const YAML::Node& params, const PluginContext& context) const;

 private:
  struct Entry {
    std::shared_ptr<Library> library;
    const IlbertPluginManifest* manifest = nullptr;
  };
  const JsonSchema& schema_of(const std::string& name) const;

  std::vector<PluginInfo> plugins_;
  std::vector<LoadError> errors_;
  std::map<std::string, Entry> entries_;
  mutable std::map<std::string, JsonSchema> schemas_;
};

}  // namespace ilbert
