// The plugin contract: a shared library exports one C entry point,
// `ilbert_plugin_manifest`, returning a PluginManifest. The only place a plugin
// is named is its ILBERT_REGISTER_PLUGIN line.
//
//   class MySegmenter : public ilbert::Segmenter { ... };
//   ILBERT_REGISTER_PLUGIN_PARAMS(MySegmenter, "my_segmenter", "1.0.0", my_params())
//
// where my_params() returns the plugin's ilbert::Params<Settings>
// declaration (ilbert/params.hpp), the one place its params are declared.
// ILBERT_REGISTER_PLUGIN(Class, Name, Version, SchemaJson) takes a schema
// text instead (a plugin without a declaration).
//
// Life cycle: constructed with no arguments, then configure(params, context)
// with params already validated against the schema (defaults filled in);
// destroyed by the library that created it, which stays loaded until then.
#pragma once

#include <yaml-cpp/yaml.h>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include "ilbert/error.hpp"
#include "ilbert/pipeline.hpp"

namespace ilbert {

/// Bumped whenever a public interface or value type changes layout.
// 9: LearnedMotion::held (the motion of a carried object); DemoSource::
//    start_take, LiveTake (live capture from the web page).
// 8: FeatureSpec::says, ActionSpec::label (words for people, docs/web.md).
// 7: IlbertPluginManifest::params_defaults (the params declaration's defaults).
// 6: motion learners (PluginKind::MotionLearner), Backend::can_follow,
//    start_following, motion_limits.
// 5: BtNode::read_at, BtNode::subtree, TickReport::visited,
//    TickReport::failed_decorators.
inline constexpr std::uint32_t kAbiVersion = 9;

enum class PluginKind {
  DemoSource,
  Extractor,
  Segmenter,
  ConditionLearner,
  Planner,
  Backend,
  Teacher,
  MotionLearner
};

/// "demo_source", "extractor", "segmenter", "condition_learner", "planner", "backend", "teacher",
/// "motion_learner"
const char* kind_name(PluginKind kind);
std::optional<PluginKind> parse_kind(std::string_view name);
/// The stage role that takes a plugin of `kind` ("demos", "extractor", "learner" ...).
const char* stage_role(PluginKind kind);

struct Pipeline;

/// What a plugin learns about where it runs, at configure time.
struct PluginContext {
  const Pipeline* pipeline = nullptr;  // null when used outside a pipeline (conformance kit)
  std::string role;                    // the stage role it fills
  std::filesystem::path base_dir;      // resolve relative params against this
  SourceLocation where;                // of its params, for the plugin's own errors
};

/// The context of the plugin filling `role` in `pipeline`: relative params
/// resolve against the pipeline's folder, errors point at the stage's params
/// (`stage`; null: the pipeline file).
PluginContext stage_context(const Pipeline& pipeline, const std::string& role,
                            const StageSpec* stage);

class Plugin {
 public:
  virtual ~Plugin() = default;
  /// Receives the validated params (schema defaults filled in). Throws
  /// InputError for a value the schema cannot express as wrong.
  virtual void configure(const YAML::Node& params, const PluginContext& context) {
    (void)params;
    (void)context;
  }
};

}  // namespace ilbert

extern "C" {
/// Stable C layout. abi_version stays the first field forever, so a kernel can
/// reject any library built against another ABI before touching the rest.
struct IlbertPluginManifest {
  std::uint32_t abi_version;
  const char* name;
  const char* kind;
  const char* version;
  const char* params_schema;  // JSON Schema (draft 7) of the params, as text
  ilbert::Plugin* (*create)();
  void (*destroy)(ilbert::Plugin*);
  // The values the plugin starts from with no params, as JSON (from its
  // params declaration, ilbert/params.hpp); null for a schema given as text.
  const char* params_defaults;
};
}

#define ILBERT_PLUGIN_EXPORT __attribute__((visibility("default")))

#define ILBERT_PLUGIN_MANIFEST_(Class, Name, Version, SchemaText, DefaultsText)                   \
  static_assert(std::is_base_of_v<::ilbert::Plugin, Class>,                                       \
                #Class " must derive from an ilbert plugin interface (ilbert::Segmenter, ...)");  \
  static_assert(std::is_default_constructible_v<Class>,                                           \
                #Class " needs a default constructor; take params in configure()");               \
  extern "C" ILBERT_PLUGIN_EXPORT const IlbertPluginManifest* ilbert_plugin_manifest() {          \
    static const IlbertPluginManifest manifest{::ilbert::kAbiVersion,                             \
                                               Name,                                              \
                                               ::ilbert::kind_name(Class::kKind),                 \
                                               Version,                                           \
                                               SchemaText,                                        \
                                               []() -> ::ilbert::Plugin* { return new Class(); }, \
                                               [](::ilbert::Plugin* p) { delete p; },             \
                                               DefaultsText};                                     \
    return &manifest;                                                                             \
  }

/// Registers `Class` as the plugin of this library. Class must derive from one
/// of the kind interfaces (which define kKind) and be default-constructible.
#define ILBERT_REGISTER_PLUGIN(Class, Name, Version, SchemaJson) \
  ILBERT_PLUGIN_MANIFEST_(Class, Name, Version, SchemaJson, nullptr)

/// The same with the params declared by `ParamsDecl` (an ilbert::Params<T>,
/// ilbert/params.hpp): its schema, and its defaults for the agreement check.
#define ILBERT_REGISTER_PLUGIN_PARAMS(Class, Name, Version, ParamsDecl)             \
  ILBERT_PLUGIN_MANIFEST_(Class, Name, Version, (ParamsDecl).schema_text().c_str(), \
                          (ParamsDecl).defaults_text().c_str())
