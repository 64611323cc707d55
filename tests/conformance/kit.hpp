// Shared state of the conformance kit: the plugin under test and its pipeline.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "ilbert/pipeline.hpp"
#include "ilbert/plugin_registry.hpp"

namespace ilbert::conformance {

struct KitConfig {
  std::string plugin;                        // library path
  std::string pipeline;                      // fixture pipeline
  std::string error;                         // why the kit cannot run
  std::unique_ptr<PluginRegistry> registry;  // the built-in plugins plus the one under test
  std::unique_ptr<Pipeline> loaded;
  std::string name;
  PluginKind kind = PluginKind::Extractor;
};

KitConfig& config();
void load_kit();

/// An instance of the plugin under test, configured from the pipeline stage
/// of its role if that stage uses it, else with default params.
template <class T>
PluginPtr<T> make_plugin(const YAML::Node* overrides = nullptr) {
  auto& c = config();
  const StageSpec* stage = c.loaded->stage(stage_role(T::kKind));
  YAML::Node params =
      stage && stage->plugin == c.name ? stage->params : YAML::Node(YAML::NodeType::Map);
  if (overrides) params = merge_yaml(params, *overrides);
  PluginContext ctx{c.loaded.get(), stage_role(T::kKind), c.loaded->dir,
                    stage ? stage->params_where : SourceLocation{c.loaded->file.string()}};
  return c.registry->create<T>(c.name, params, ctx);
}

/// A fresh temporary folder, removed at exit.
std::filesystem::path temp_dir(const std::string& tag);

}  // namespace ilbert::conformance
