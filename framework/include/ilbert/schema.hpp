// JSON Schema (draft 7, via valijson) applied to YAML documents, with every
// problem reported at the YAML line and column it concerns.
#pragma once

#include <yaml-cpp/yaml.h>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ilbert/error.hpp"

namespace ilbert {

class JsonSchema {
 public:
  /// Parses schema text. `name` appears in errors about the schema itself.
  /// Throws InputError if the text is not a valid JSON Schema.
  static JsonSchema parse(std::string_view json, const std::string& name);

  JsonSchema();
  ~JsonSchema();
  JsonSchema(JsonSchema&&) noexcept;
  JsonSchema& operator=(JsonSchema&&) noexcept;

  /// Every violation in `doc`, each located in `file` at the offending node
  /// (for an unknown key: at the key). Plain YAML scalars are typed by the
  /// YAML 1.2 core schema (1 is an integer, 1.5 a number, true a boolean,
  /// ~ null); quoted scalars are strings. Messages name the offending path,
  /// prefixed with `path_prefix` ("stages.learner.params") if given.
  std::vector<InputError> validate(const YAML::Node& doc, const std::string& file,
                                   const std::string& path_prefix = {}) const;

  /// `doc` with the schema's `default`s filled in for absent object members,
  /// recursively. Does not validate.
  YAML::Node with_defaults(const YAML::Node& doc) const;

  /// The schema text it was parsed from.
  const std::string& text() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The YAML mark of `node` as a location in `file` (1-based line/column).
SourceLocation location_of(const YAML::Node& node, const std::string& file);

/// A deep copy of `node` whose nodes (keys too) keep the marks of the
/// originals: YAML::Clone drops them, and every error about a copied param
/// (a plugin's params with defaults filled in, a scenario's overrides
/// merged over them) would otherwise be reported at line 1, column 1.
YAML::Node clone_with_marks(const YAML::Node& node);

}  // namespace ilbert
