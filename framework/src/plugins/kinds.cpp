#include <array>

#include "ilbert/plugin.hpp"

namespace ilbert {

namespace {
struct KindInfo {
  PluginKind kind;
  const char* name;
  const char* role;
};
constexpr std::array<KindInfo, 8> kKinds{{
    {PluginKind::DemoSource, "demo_source", "demos"},
    {PluginKind::Extractor, "extractor", "extractor"},
    {PluginKind::Segmenter, "segmenter", "segmenter"},
    {PluginKind::ConditionLearner, "condition_learner", "learner"},
    {PluginKind::Planner, "planner", "planner"},
    {PluginKind::Backend, "backend", "backend"},
    {PluginKind::Teacher, "teacher", "teacher"},
    {PluginKind::MotionLearner, "motion_learner", "motion"},
}};
}  // namespace

const char* kind_name(PluginKind kind) {
  for (const auto& k : kKinds)
    if (k.kind == kind) return k.name;
  return "?";
}

std::optional<PluginKind> parse_kind(std::string_view name) {
  for (const auto& k : kKinds)
    if (name == k.name) return k.kind;
  return std::nullopt;
}

const char* stage_role(PluginKind kind) {
  for (const auto& k : kKinds)
    if (k.kind == kind) return k.role;
  return "?";
}

}  // namespace ilbert
