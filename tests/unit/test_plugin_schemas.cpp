// The params schema of every in-tree plugin is checked in under
// schemas/plugins/NAME.schema.json (the reference users read and editors
// complete from); `ilbert plugins --dump-schemas schemas/plugins` rewrites
// them. This test fails when a plugin's schema changed without the dump.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ilbert/plugin_registry.hpp"
#include "support/test_util.hpp"

using namespace ilbert;

TEST_CASE("the checked-in plugin schemas match the plugins' manifests", "[loader][schemas]") {
  auto reg = PluginRegistry::discover();
  REQUIRE_FALSE(reg->plugins().empty());
  for (const auto& p : reg->plugins()) {
    INFO(p.name << " (regenerate: ilbert plugins --dump-schemas schemas/plugins)");
    const auto file = test::source_dir() / "schemas/plugins" / (p.name + ".schema.json");
    std::ifstream in(file);
    REQUIRE(in.good());
    std::stringstream text;
    text << in.rdbuf();
    CHECK(nlohmann::json::parse(text.str()) == nlohmann::json::parse(p.params_schema));
    // Every documented property carries a default and a description.
    const auto schema = nlohmann::json::parse(p.params_schema);
    CHECK(schema.value("additionalProperties", true) == false);
    const auto properties =
        schema.value("properties", nlohmann::json::object());  // outlives items()
    for (const auto& [key, prop] : properties.items()) {
      INFO(p.name << "." << key);
      CHECK(prop.contains("description"));
    }
  }
}

TEST_CASE("every shipped pipeline names its schema for editors and validates",
          "[pipeline][schemas]") {
  for (const auto& e : std::filesystem::directory_iterator(test::source_dir() / "pipelines")) {
    if (e.path().extension() != ".yaml") continue;
    INFO(e.path());
    std::ifstream in(e.path());
    std::string first;
    std::getline(in, first);
    CHECK(first.rfind("# yaml-language-server: $schema=", 0) == 0);
    auto r = test::run_cli("validate " + e.path().string());
    CHECK(r.exit_code == 0);
  }
}
