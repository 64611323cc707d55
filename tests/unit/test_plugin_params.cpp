// Params declared once (ilbert/params.hpp): the schema, the struct's values
// and the docs table come from one declaration, for the declaration type
// itself and for every in-tree plugin.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ilbert/params.hpp"
#include "ilbert/plugin_registry.hpp"
#include "ilbert/schema.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
using json = nlohmann::json;

namespace {

enum class Mode { Fast, Careful };

struct Example {
  int count = 3;
  double rate = 0.25;
  bool on = true;
  std::string name = "p";
  std::vector<std::string> skip{"nothing"};
  std::array<double, 3> where{0.5, -0.25, 1};
  std::map<std::string, std::string> names{{"WRIST", "hand.wrist"}};
  Mode mode = Mode::Careful;
  struct Camera {
    int width = 640;
    double fx = 500;
  } camera;
  ParamNode rules;
  std::string address;
};

const Params<Example>& example_params() {
  static const auto p =
      Params<Example>("example params", "An example.")
          .add("count", &Example::count, "How many.")
          .min(1)
          .add("rate", &Example::rate, "How often.")
          .min(0)
          .max(1)
          .add("on", &Example::on, "Whether.")
          .add("name", &Example::name, "A folder name.")
          .format("file-name")
          .add("skip", &Example::skip, "Labels to skip.")
          .add("where", &Example::where, "A point.")
          .add("names", &Example::names, "File name -> entity.")
          .choice("mode", &Example::mode, {{"fast", Mode::Fast}, {"careful", Mode::Careful}},
                  "How to go.")
          .group("camera", "The camera.")
          .add(
              "camera.width", [](Example& e) -> int& { return e.camera.width; }, "Width, px.")
          .min(16)
          .add(
              "camera.fx", [](Example& e) -> double& { return e.camera.fx; }, "Focal length.")
          .above(0)
          .raw(
              "rules", &Example::rules,
              R"({"type": "array", "items": {"type": "object", "properties": {"next": {"type": "string"}, "when": {"type": "array", "default": []}}}})",
              R"([{"next": "done"}])", "Rules, read by the plugin.")
          .add("address", &Example::address, "Where to connect.")
          .required()
          .min_length(1);
  return p;
}

}  // namespace

TEST_CASE("a params declaration makes the schema with the struct's defaults and ranges",
          "[params]") {
  const json s = json::parse(example_params().schema_text());
  CHECK(s["title"] == "example params");
  CHECK(s["additionalProperties"] == false);
  CHECK(s["required"] == json::array({"address"}));
  const json& p = s["properties"];
  CHECK(p["count"] == json::parse(R"({"type": "integer", "minimum": 1, "default": 3,
                                      "description": "How many."})"));
  CHECK(p["rate"]["default"] == 0.25);
  CHECK(p["rate"]["maximum"] == 1);
  CHECK(p["on"]["type"] == "boolean");
  CHECK(p["name"]["format"] == "file-name");
  CHECK(p["skip"]["items"]["type"] == "string");
  CHECK(p["skip"]["default"] == json::array({"nothing"}));
  CHECK(p["where"]["minItems"] == 3);
  CHECK(p["where"]["maxItems"] == 3);
  CHECK(p["where"]["default"] == json::array({0.5, -0.25, 1}));
  CHECK(p["names"]["additionalProperties"]["type"] == "string");
  CHECK(p["mode"]["enum"] == json::array({"fast", "careful"}));
  CHECK(p["mode"]["default"] == "careful");
  CHECK(p["camera"]["type"] == "object");
  CHECK(p["camera"]["additionalProperties"] == false);
  CHECK(p["camera"]["properties"]["width"]["default"] == 640);
  CHECK(p["camera"]["properties"]["fx"]["exclusiveMinimum"] == 0);
  CHECK(p["rules"]["items"]["properties"]["next"]["type"] == "string");
  CHECK(p["rules"]["default"] == json::parse(R"([{"next": "done"}])"));
  CHECK_FALSE(p["address"].contains("default"));
  CHECK(p["address"]["minLength"] == 1);
}

TEST_CASE("a params declaration reads YAML into the struct: given values, else defaults",
          "[params]") {
  const YAML::Node yaml = YAML::Load(
      "count: 7\nmode: fast\nskip: [a, b]\nwhere: [1, 2, 3]\ncamera: {fx: 321.5}\n"
      "names: {THUMB_TIP: hand.thumb}\nrules: [{next: grasp}]\naddress: tcp://x:1\n");
  const Example e = example_params().read(yaml, SourceLocation{"p.yaml"});
  CHECK(e.count == 7);
  CHECK(e.mode == Mode::Fast);
  CHECK(e.skip == std::vector<std::string>{"a", "b"});
  CHECK(e.where == std::array<double, 3>{1, 2, 3});
  CHECK(e.camera.fx == 321.5);
  CHECK(e.camera.width == 640);  // absent: the struct's default
  CHECK(e.rate == 0.25);
  CHECK(e.names == std::map<std::string, std::string>{{"THUMB_TIP", "hand.thumb"}});
  CHECK(e.address == "tcp://x:1");
  // A raw param keeps its YAML with its line, and gets its items' defaults.
  REQUIRE((*e.rules).IsSequence());
  CHECK((*e.rules)[0]["next"].as<std::string>() == "grasp");
  CHECK((*e.rules)[0]["when"].IsSequence());
  CHECK(location_of((*e.rules)[0]["next"], "p.yaml").line == 7);

  const Example d = example_params().read(YAML::Node(), SourceLocation{"p.yaml"});
  CHECK(d.count == 3);
  CHECK(d.mode == Mode::Careful);
  CHECK((*d.rules)[0]["next"].as<std::string>() == "done");
  CHECK(json::parse(example_params().defaults_text())["camera"]["width"] == 640);
  CHECK_FALSE(json::parse(example_params().defaults_text()).contains("address"));  // required
}

TEST_CASE("a value the declared type cannot hold is an error at its line", "[params]") {
  const YAML::Node yaml = YAML::Load("count: 2\ncamera:\n  width: wide\n");
  try {
    (void)example_params().read(yaml, SourceLocation{"p.yaml"});
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.where().file == "p.yaml");
    CHECK(e.where().line == 3);
    CHECK(std::string(e.what()).find("camera.width") != std::string::npos);
  }
}

TEST_CASE("the agreement check finds a schema default the struct does not start from", "[params]") {
  PluginInfo info;
  info.name = "drifted";
  info.params_schema = example_params().schema_text();
  info.params_defaults = example_params().defaults_text();
  CHECK(params_disagreements(info).empty());
  // A schema written by hand beside the struct, with another default.
  json s = json::parse(info.params_schema);
  s["properties"]["camera"]["properties"]["width"]["default"] = 1280;
  info.params_schema = s.dump();
  const auto problems = params_disagreements(info);
  REQUIRE(problems.size() == 1);
  CHECK(problems[0].find("camera.width") != std::string::npos);
  // A plugin registered with a schema text and no declaration.
  info.params_defaults.clear();
  CHECK(params_disagreements(info).size() == 1);
}

TEST_CASE("every plugin's schema, struct defaults and docs table come from one declaration",
          "[params][schemas]") {
  auto reg = PluginRegistry::discover();
  REQUIRE(reg->plugins().size() >= 15);
  for (const auto& p : reg->plugins()) {
    if (p.library.parent_path() != std::filesystem::path(ILBERT_PLUGIN_DIR)) continue;
    INFO(p.name);
    for (const auto& problem : params_disagreements(p)) FAIL_CHECK(problem);
    // The table names every param of the schema with its default.
    const std::string table = params_reference({p});
    const json s = json::parse(p.params_schema);
    for (const auto& [key, prop] : s["properties"].items()) {
      INFO(key);
      const std::string row = "| `" + key + "` | ";
      REQUIRE(table.find(row) != std::string::npos);
      if (prop.contains("default")) {
        const std::string line =
            table.substr(table.find(row), table.find('\n', table.find(row)) - table.find(row));
        CHECK(line.find("`" + prop["default"].dump() + "`") != std::string::npos);
      }
    }
  }
  INFO("regenerate: ilbert plugins --dump-params-doc docs/plugin-params.md");
  CHECK(test::read_text(test::source_dir() / "docs/plugin-params.md") ==
        params_reference(reg->plugins()));
}

TEST_CASE("an unknown or out-of-range plugin param is an error at its line, exit 2",
          "[params][validate]") {
  test::TempDir dir("params_errors");
  std::filesystem::copy(test::source_dir() / "pipelines/worlds", dir / "worlds",
                        std::filesystem::copy_options::recursive);
  std::string text = test::read_text(test::source_dir() / "pipelines/pick_place.yaml");
  const std::string learner = "  learner: {plugin: ilbert_conditions}\n";
  const auto at = text.find(learner);
  REQUIRE(at != std::string::npos);
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
  for (const auto& [params, what] : std::vector<std::pair<std::string, std::string>>{
           {"{m1_minn: 0.3}", "m1_minn"}, {"{delta: 0}", "delta"}, {"{goal: somewhere}", "goal"}}) {
    INFO(params);
    std::string bad = text;
    bad.replace(at, learner.size(),
                "  learner:\n    plugin: ilbert_conditions\n    params: " + params + "\n");
    test::write_text(dir / "pipeline.yaml", bad);
    const auto r = test::run_cli("validate " + (dir / "pipeline.yaml").string());
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("pipeline.yaml:" + std::to_string(line + 2) + ":") != std::string::npos);
    CHECK(r.err.find(what) != std::string::npos);
  }
}
