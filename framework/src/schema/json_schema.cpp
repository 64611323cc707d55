// JSON Schema validation of YAML documents.
//
// The YAML is converted to JSON with YAML 1.2 core-schema typing (so `1.5` is a
// number and `"1.5"` a string, which valijson's own yaml-cpp adapter cannot
// tell apart: it calls every scalar a string), validated by valijson with
// strong types, and each error's context path is walked back through the YAML
// to the node it names, whose mark gives line and column.
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validator.hpp>

#include "ilbert/params.hpp"
#include "ilbert/schema.hpp"

// yaml-cpp offers no way to set a node's mark, but befriends every
// specialisation of as_if: this one reaches the node to set it.
namespace ilbert {
struct ilbert_yaml_marks {};
}  // namespace ilbert
using ilbert::ilbert_yaml_marks;
namespace YAML {
template <>
struct as_if<ilbert_yaml_marks, void> {
  static void set_mark(const Node& node, const Mark& mark) {
    if (node.m_pNode) node.m_pNode->set_mark(mark);
  }
};
}  // namespace YAML

namespace ilbert {

namespace {

using json = nlohmann::json;

/// YAML 1.2 core schema resolution of a plain scalar.
json scalar_to_json(const YAML::Node& node) {
  const std::string& s = node.Scalar();
  if (node.Tag() == "!" || node.Tag() == "tag:yaml.org,2002:str") return s;  // quoted
  static const std::regex kInt(R"([-+]?[0-9]+)");
  static const std::regex kFloat(R"([-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?)");
  if (s.empty() || s == "~" || s == "null" || s == "Null" || s == "NULL") return nullptr;
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  // A number beyond double's range stays a string: the schema then reports a
  // wrong type at its line, where stod would throw out_of_range.
  auto real = [&]() -> json {
    errno = 0;
    const double v = std::strtod(s.c_str(), nullptr);
    if (errno == ERANGE && std::isinf(v)) return s;
    return v;
  };
  if (std::regex_match(s, kInt)) {
    try {
      return std::stoll(s);
    } catch (const std::out_of_range&) {
      return real();
    }
  }
  if (std::regex_match(s, kFloat)) return real();
  if (s == ".inf" || s == "+.inf" || s == ".Inf") return std::numeric_limits<double>::infinity();
  if (s == "-.inf" || s == "-.Inf") return -std::numeric_limits<double>::infinity();
  return s;
}

/// A mapping key that is not a scalar (`{a: 1}: x`, `[a]: x`): YAML allows
/// it, no schema of ours does; reported where it is.
struct NonScalarKey {
  YAML::Mark mark;
};

json to_json(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      return nullptr;
    case YAML::NodeType::Scalar:
      return scalar_to_json(node);
    case YAML::NodeType::Sequence: {
      json a = json::array();
      for (const auto& item : node) a.push_back(to_json(item));
      return a;
    }
    case YAML::NodeType::Map: {
      json o = json::object();
      for (const auto& kv : node) {
        if (!kv.first.IsScalar()) throw NonScalarKey{kv.first.Mark()};
        o[kv.first.Scalar()] = to_json(kv.second);
      }
      return o;
    }
  }
  return nullptr;
}

/// The YAML node (or map key) a valijson context path names, as far as it
/// can be followed.
struct Located {
  YAML::Node node;
  bool found_key = false;
};

Located follow(const YAML::Node& doc, const std::vector<std::string>& context) {
  YAML::Node cur = doc;
  for (size_t i = 1; i < context.size(); ++i) {  // [0] is "<root>"
    const std::string& el = context[i];
    if (el.size() < 2 || el.front() != '[' || el.back() != ']') break;
    const std::string key = el.substr(1, el.size() - 2);
    if (cur.IsSequence()) {
      size_t idx = 0;
      try {
        idx = std::stoul(key);
      } catch (...) {
        break;
      }
      if (idx >= cur.size()) break;
      cur.reset(cur[idx]);
    } else if (cur.IsMap()) {
      YAML::Node next;
      bool ok = false;
      for (const auto& kv : cur)
        if (kv.first.Scalar() == key) {
          next.reset(kv.second);
          ok = true;
          break;
        }
      if (!ok) break;
      cur.reset(next);
    } else {
      break;
    }
  }
  return {cur, false};
}

/// The key a valijson "unknown key" description names.
std::optional<std::string> unknown_key(const std::string& description) {
  static const std::regex kUnwanted(
      R"(could not be validated using 'properties' or 'additionalProperties' constraints: '(.*)'\.)");
  std::smatch m;
  if (!std::regex_search(description, m, kUnwanted)) return std::nullopt;
  return m[1].str();
}

/// For "...: 'name'." messages about unknown keys: the key node's mark.
std::optional<YAML::Mark> unknown_key_mark(const YAML::Node& map, const std::string& description,
                                           std::string* key_out) {
  const auto key = unknown_key(description);
  if (!map.IsMap() || !key) return std::nullopt;
  for (const auto& kv : map)
    if (kv.first.Scalar() == *key) {
      *key_out = *key;
      return kv.first.Mark();
    }
  return std::nullopt;
}

/// Removes `key` from the object a valijson context path names in `target`.
bool drop_key(json& target, const std::vector<std::string>& context, const std::string& key) {
  json* cur = &target;
  for (size_t i = 1; i < context.size(); ++i) {  // [0] is "<root>"
    const std::string& el = context[i];
    if (el.size() < 2 || el.front() != '[' || el.back() != ']') return false;
    const std::string k = el.substr(1, el.size() - 2);
    if (cur->is_array()) {
      const bool digits = !k.empty() && std::all_of(k.begin(), k.end(), ::isdigit);
      if (!digits || std::stoul(k) >= cur->size()) return false;
      cur = &(*cur)[std::stoul(k)];
    } else if (cur->is_object() && cur->contains(k)) {
      cur = &(*cur)[k];
    } else {
      return false;
    }
  }
  return cur->is_object() && cur->erase(key) > 0;
}

std::string path_string(const std::vector<std::string>& context, const std::string& prefix) {
  std::string s = prefix;
  for (size_t i = 1; i < context.size(); ++i) {
    std::string key = context[i].substr(1, context[i].size() - 2);
    bool index = !key.empty() && std::all_of(key.begin(), key.end(), ::isdigit);
    if (index)
      s += "[" + key + "]";
    else
      s += (s.empty() ? "" : ".") + key;
  }
  return s.empty() ? "document" : s;
}

/// valijson's descriptions, made shorter and phrased for a YAML author.
std::string humane(const std::string& description) {
  static const std::vector<std::pair<std::regex, std::string>> kRewrites = {
      {std::regex(
           R"(Object contains a property that could not be validated using 'properties' or 'additionalProperties' constraints: '(.*)'\.)"),
       "unknown key '$1'"},
      {std::regex(R"(Missing required property '(.*)'\.)"), "missing required key '$1'"},
      {std::regex(R"(Value type not permitted by 'type' constraint\.)"), "wrong type"},
      {std::regex(R"(Failed to match against any enum values\.)"),
       "value is not one of the allowed values"},
  };
  for (const auto& [re, out] : kRewrites)
    if (std::regex_search(description, re)) return std::regex_replace(description, re, out);
  return description;
}

YAML::Node fill_defaults(const YAML::Node& doc, const json& schema) {
  YAML::Node out = clone_with_marks(doc);
  if (!schema.is_object()) return out;
  if (schema.contains("properties") && (out.IsMap() || out.IsNull() || !out.IsDefined())) {
    if (!out.IsMap()) out = YAML::Node(YAML::NodeType::Map);
    for (const auto& [key, sub] : schema["properties"].items()) {
      const YAML::Node& view = out;
      if (view[key]) {
        out[key] = fill_defaults(view[key], sub);
      } else if (sub.is_object() && sub.contains("default")) {
        // The default itself gets its members' defaults (a `{}` default of
        // an object whose properties have defaults of their own).
        out[key] = fill_defaults(YAML::Load(sub["default"].dump()), sub);
      }
    }
  }
  if (schema.contains("items") && schema["items"].is_object() && out.IsSequence()) {
    for (size_t i = 0; i < out.size(); ++i) out[i] = fill_defaults(out[i], schema["items"]);
  }
  return out;
}

/// Why `s` is not one file or folder name (the `file-name` format), or "".
std::string not_a_file_name(const std::string& s) {
  if (s == "." || s == "..") return "is not a file name";
  if (s.find('/') != std::string::npos)
    return "must be one file or folder name, without '/' (it would leave the folder it is "
           "written in)";
  for (unsigned char c : s)
    if (c < 0x20 || c == 0x7f) return "holds a control character";
  return {};
}

/// Why the file or folder `value` (the `path` format, relative to `file`'s
/// folder) cannot be read, or "": a FIFO or device would block or never end,
/// a symlink loop never resolves. A missing path is the plugin's to report.
std::string not_readable_path(const std::string& value, const std::string& file) {
  if (value.empty()) return {};
  std::filesystem::path p(value);
  if (p.is_relative()) p = std::filesystem::path(file).parent_path() / p;
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0)
    return errno == ELOOP ? "'" + value + "' is a symlink loop" : std::string();
  if (S_ISREG(st.st_mode) || S_ISDIR(st.st_mode)) return {};
  return "'" + value + "' is a " +
         (S_ISFIFO(st.st_mode)   ? "FIFO"
          : S_ISSOCK(st.st_mode) ? "socket"
                                 : "device") +
         ", not a regular file or folder";
}

/// What valijson leaves alone: the `format: file-name` and `format: path`
/// markers (docs/plugins.md) -- a name that would make a writer leave its
/// output folder, or a path to a special file -- and integers readers take
/// as `int` that do not fit one (unless the schema's maximum says more).
void check_path_formats(const YAML::Node& doc, const json& schema, const std::string& file,
                        const std::string& path, std::vector<InputError>& out) {
  if (!schema.is_object() || !doc.IsDefined()) return;
  if (doc.IsScalar() && schema.value("type", "") == "integer") {
    const json v = scalar_to_json(doc);
    const double most = schema.value("maximum", double(std::numeric_limits<int>::max()));
    const double least = schema.value("minimum", double(std::numeric_limits<int>::min()));
    if (v.is_number() &&
        (v.get<double>() > std::max(most, double(std::numeric_limits<int>::max())) ||
         v.get<double>() < std::min(least, double(std::numeric_limits<int>::min()))))
      out.emplace_back(location_of(doc, file), (path.empty() ? "document" : path) + ": " +
                                                   doc.Scalar() +
                                                   " does not fit in a 32-bit integer");
    return;
  }
  if (doc.IsScalar() && schema.value("format", "") != "") {
    const std::string format = schema.value("format", "");
    std::string why;
    if (format == "file-name")
      why = not_a_file_name(doc.Scalar());
    else if (format == "path")
      why = not_readable_path(doc.Scalar(), file);
    if (!why.empty())
      out.emplace_back(location_of(doc, file),
                       (path.empty() ? "document" : path) + ": " +
                           (format == "file-name" ? "'" + doc.Scalar() + "' " : "") + why);
    return;
  }
  auto child = [&](const std::string& key) { return path.empty() ? key : path + "." + key; };
  if (doc.IsMap()) {
    const json props = schema.value("properties", json::object());
    const json extra = schema.value("additionalProperties", json());
    for (const auto& kv : doc) {
      if (!kv.first.IsScalar()) continue;
      const std::string key = kv.first.Scalar();
      if (props.contains(key))
        check_path_formats(kv.second, props[key], file, child(key), out);
      else if (extra.is_object())
        check_path_formats(kv.second, extra, file, child(key), out);
    }
  } else if (doc.IsSequence() && schema.contains("items")) {
    for (std::size_t i = 0; i < doc.size(); ++i)
      check_path_formats(doc[i], schema["items"], file, path + "[" + std::to_string(i) + "]", out);
  }
}

}  // namespace

// Declared in params.hpp: a raw param's value in a plugin's defaults, typed
// as validation types it.
std::string params_detail::yaml_json(const YAML::Node& node) {
  try {
    return to_json(node).dump();
  } catch (const NonScalarKey&) {
    return "null";
  }
}

struct JsonSchema::Impl {
  std::string text;
  json doc;
  valijson::Schema schema;
};

JsonSchema::JsonSchema() : impl_(std::make_unique<Impl>()) {}
JsonSchema::~JsonSchema() = default;
JsonSchema::JsonSchema(JsonSchema&&) noexcept = default;
JsonSchema& JsonSchema::operator=(JsonSchema&&) noexcept = default;

JsonSchema JsonSchema::parse(std::string_view text, const std::string& name) {
  JsonSchema s;
  s.impl_->text = std::string(text);
  try {
    s.impl_->doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(SourceLocation{name, 0, 0},
                     std::string("params schema is not JSON: ") + e.what());
  }
  try {
    valijson::SchemaParser parser;
    valijson::adapters::NlohmannJsonAdapter adapter(s.impl_->doc);
    parser.populateSchema(adapter, s.impl_->schema);
  } catch (const std::exception& e) {
    throw InputError(SourceLocation{name, 0, 0},
                     std::string("not a valid JSON Schema: ") + e.what());
  }
  return s;
}

std::vector<InputError> JsonSchema::validate(const YAML::Node& doc, const std::string& file,
                                             const std::string& path_prefix) const {
  json target;
  try {
    target = to_json(doc);
  } catch (const NonScalarKey& k) {
    return {InputError(SourceLocation{file, k.mark.line + 1, k.mark.column + 1},
                       "a mapping key must be a plain name, not a list or a mapping")};
  }
  valijson::Validator validator(valijson::Validator::kStrongTypes);
  std::vector<valijson::ValidationResults::Error> errors;
  // valijson names only the first unknown key of a mapping. Each one found
  // is dropped from the JSON copy and the document validated again, so a
  // mapping with several unknown keys reports every one of them.
  for (;;) {  // every round drops at least one key, or ends
    valijson::ValidationResults results;
    valijson::adapters::NlohmannJsonAdapter adapter(target);
    if (validator.validate(impl_->schema, adapter, &results)) break;
    bool dropped = false;
    valijson::ValidationResults::Error e;
    while (results.popError(e)) {
      if (auto key = unknown_key(e.description))
        dropped = drop_key(target, e.context, *key) || dropped;
      errors.push_back(e);
    }
    if (!dropped) break;
  }
  if (errors.empty()) {
    std::vector<InputError> paths;
    check_path_formats(doc, impl_->doc, file, path_prefix, paths);
    return paths;
  }
  // valijson reports a failing leaf and then each enclosing property and
  // item again ("Failed to validate against schema associated with property
  // name ..."); those wrappers only repeat the leaf, so they are dropped.
  std::vector<InputError> out;
  for (size_t i = 0; i < errors.size(); ++i) {
    const std::string& d = errors[i].description;
    const bool wrapper =
        d.rfind("Failed to validate against schema associated with property", 0) == 0 ||
        d.rfind("Failed to validate item #", 0) == 0 ||
        d.rfind("Failed to validate against child schema", 0) == 0 ||
        d.rfind("Failed to validate against schema associated with additional", 0) == 0 ||
        d.rfind("Failed to validate against additional properties schema", 0) == 0;
    if (wrapper && errors.size() > 1) continue;
    Located at = follow(doc, errors[i].context);
    std::string key;
    SourceLocation where = location_of(at.node, file);
    if (auto mark = unknown_key_mark(at.node, d, &key)) {
      where = SourceLocation{file, mark->line + 1, mark->column + 1};
    }
    std::string msg = path_string(errors[i].context, path_prefix) + ": " + humane(d);
    bool dup = false;
    for (const auto& o : out) dup = dup || (o.message() == msg && o.where().line == where.line);
    if (!dup) out.emplace_back(where, msg);
  }
  std::stable_sort(out.begin(), out.end(), [](const InputError& a, const InputError& b) {
    return std::pair(a.where().line, a.where().column) <
           std::pair(b.where().line, b.where().column);
  });
  return out;
}

YAML::Node JsonSchema::with_defaults(const YAML::Node& doc) const {
  return fill_defaults(doc, impl_->doc);
}

const std::string& JsonSchema::text() const { return impl_->text; }

namespace {

// `to` has the structure of `from` (a fresh YAML::Clone of it): copy every
// mark across, keys included.
void copy_marks(const YAML::Node& from, const YAML::Node& to) {
  YAML::as_if<ilbert_yaml_marks, void>::set_mark(to, from.Mark());
  if (from.IsMap() && to.IsMap()) {
    auto a = from.begin();
    auto b = to.begin();
    for (; a != from.end() && b != to.end(); ++a, ++b) {
      copy_marks(a->first, b->first);
      copy_marks(a->second, b->second);
    }
  } else if (from.IsSequence() && to.IsSequence()) {
    for (std::size_t i = 0; i < from.size() && i < to.size(); ++i) copy_marks(from[i], to[i]);
  }
}

}  // namespace

YAML::Node clone_with_marks(const YAML::Node& node) {
  YAML::Node out = YAML::Clone(node);
  if (node.IsDefined()) copy_marks(node, out);
  return out;
}

SourceLocation location_of(const YAML::Node& node, const std::string& file) {
  if (!node.IsDefined()) return SourceLocation{file, 0, 0};
  const YAML::Mark m = node.Mark();
  if (m.is_null()) return SourceLocation{file, 0, 0};
  return SourceLocation{file, m.line + 1, m.column + 1};
}

}  // namespace ilbert
