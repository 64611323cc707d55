// JSON Schema over YAML: core-schema typing and defaults.
#include <catch2/catch.hpp>

#include "ilbert/schema.hpp"

using namespace ilbert;

namespace {
const char* kSchema = R"({
  "type": "object", "additionalProperties": false,
  "properties": {
    "rate": {"type": "number", "default": 0.5},
    "name": {"type": "string", "default": "x"},
    "tracking": {"type": "object", "default": {}, "additionalProperties": false,
                 "properties": {"noise": {"type": "number", "default": 0.002}, "dropouts": {"type": "integer", "default": 3}}}
  }
})";
}

TEST_CASE("plain scalars are typed by the YAML 1.2 core schema, quoted ones are strings",
          "[schema]") {
  const JsonSchema s = JsonSchema::parse(kSchema, "test");
  CHECK(s.validate(YAML::Load("rate: 1.5e-2\nname: abc"), "f.yaml").empty());
  CHECK(s.validate(YAML::Load("rate: 3"), "f.yaml").empty());  // an integer is a number
  auto e = s.validate(YAML::Load("rate: \"1.5\""), "f.yaml");
  REQUIRE(e.size() == 1);
  CHECK(std::string(e[0].what()) == "f.yaml:1:7: rate: wrong type");
  e = s.validate(YAML::Load("name: 12"), "f.yaml");
  REQUIRE(e.size() == 1);
  CHECK(e[0].message() == "name: wrong type");
  e = s.validate(YAML::Load("tracking: {noise: small, drop: 1}"), "f.yaml");
  REQUIRE(e.size() == 2);
}

TEST_CASE("defaults fill absent members, also inside a defaulted object", "[schema]") {
  const JsonSchema s = JsonSchema::parse(kSchema, "test");
  YAML::Node filled = s.with_defaults(YAML::Load("name: y"));
  CHECK(filled["name"].as<std::string>() == "y");
  CHECK(filled["rate"].as<double>() == 0.5);
  CHECK(filled["tracking"]["noise"].as<double>() == 0.002);
  CHECK(filled["tracking"]["dropouts"].as<int>() == 3);
  YAML::Node partial = s.with_defaults(YAML::Load("tracking: {noise: 0.01}"));
  CHECK(partial["tracking"]["noise"].as<double>() == 0.01);
  CHECK(partial["tracking"]["dropouts"].as<int>() == 3);
}

TEST_CASE("a schema that is not JSON is an input error", "[schema]") {
  CHECK_THROWS_WITH(JsonSchema::parse("{not json", "lib.so"),
                    Catch::Contains("lib.so: params schema is not JSON"));
}
