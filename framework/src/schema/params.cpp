// A plugin's params declaration (params.hpp): the schema text assembled from
// the fields, reading a YAML map into a struct, and the reference tables
// derived from the schema.
#include "ilbert/params.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>

#include "ilbert/plugin_registry.hpp"
#include "ilbert/schema.hpp"

namespace ilbert {

using ojson = nlohmann::ordered_json;

namespace params_detail {

std::string quote(std::string_view s) { return ojson(std::string(s)).dump(); }

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  if (v == std::floor(v) && std::fabs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  char buf[32];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace params_detail

namespace {

std::string parent_of(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? std::string() : path.substr(0, dot);
}

std::string leaf_of(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? path : path.substr(dot + 1);
}

/// The node at `path` ("camera.width") under `root`, or an undefined node.
YAML::Node at_path(const YAML::Node& root, const std::string& path) {
  YAML::Node cur = root;
  std::size_t from = 0;
  while (true) {
    const auto dot = path.find('.', from);
    const std::string key = path.substr(from, dot == std::string::npos ? dot : dot - from);
    if (!cur.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& view = cur;
    const YAML::Node next = view[key];
    if (!next) return YAML::Node(YAML::NodeType::Undefined);
    cur.reset(next);  // operator= would write `next` into the node cur refers to
    if (dot == std::string::npos) return cur;
    from = dot + 1;
  }
}

}  // namespace

ParamTable::ParamTable(std::string title, std::string description)
    : title_(std::move(title)), description_(std::move(description)) {}
ParamTable::~ParamTable() = default;
ParamTable::ParamTable(const ParamTable& o)
    : title_(o.title_), description_(o.description_), fields_(o.fields_) {}

ParamField& ParamTable::push(ParamField f) {
  const std::string parent = parent_of(f.path);
  if (!parent.empty()) {
    bool found = false;
    for (const auto& g : fields_) found = found || (g.group && g.path == parent);
    if (!found)
      throw LogicError(title_ + ": param '" + f.path + "' is in group '" + parent +
                       "', declared nowhere before it");
  }
  for (const auto& g : fields_)
    if (g.path == f.path) throw LogicError(title_ + ": param '" + f.path + "' declared twice");
  schema_text_.clear();
  schema_.reset();
  fields_.push_back(std::move(f));
  return fields_.back();
}

ParamField& ParamTable::last() {
  if (fields_.empty()) throw LogicError(title_ + ": a constraint before any param");
  return fields_.back();
}

const std::string& ParamTable::schema_text(const void* defaults) const {
  const std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (!schema_text_.empty()) return schema_text_;
  // The properties and required names of the object at `parent` ("" = top).
  auto object_body = [&](const std::string& parent, auto&& self) -> std::string {
    std::string props, required;
    for (const auto& f : fields_) {
      if (parent_of(f.path) != parent) continue;
      std::string p;
      if (f.group) {
        p = R"({"type": "object", "additionalProperties": false)" + self(f.path, self);
      } else {
        std::string items;
        for (const auto& c : f.item_constraints) items += c;
        p = "{" + f.type_schema(items);
        if (f.raw) {  // a fragment of its own: `{...}` without the braces
          const auto open = p.find('{', 1), close = p.rfind('}');
          if (open == std::string::npos || close == std::string::npos || close < open)
            throw LogicError(title_ + ": raw param '" + f.path + "' has no JSON object schema");
          p = "{" + p.substr(open + 1, close - open - 1);
        }
      }
      for (const auto& c : f.constraints) p += c;
      p += R"(, "description": )" + params_detail::quote(f.description);
      if (!f.required)
        p += R"(, "default": )" + (f.group ? std::string("{}")
                                   : f.raw ? f.raw_default
                                           : f.json(defaults));
      p += "}";
      props += (props.empty() ? "" : ", ") + params_detail::quote(leaf_of(f.path)) + ": " + p;
      if (f.required)
        required += (required.empty() ? "" : ", ") + params_detail::quote(leaf_of(f.path));
    }
    std::string body;
    if (!required.empty()) body += R"(, "required": [)" + required + "]";
    return body + R"(, "properties": {)" + props + "}";
  };
  std::string text = R"({"$schema": "http://json-schema.org/draft-07/schema#", "title": )" +
                     params_detail::quote(title_);
  if (!description_.empty()) text += R"(, "description": )" + params_detail::quote(description_);
  text +=
      R"(, "type": "object", "additionalProperties": false)" + object_body("", object_body) + "}";
  try {
    schema_text_ = ojson::parse(text).dump(2);
  } catch (const nlohmann::json::exception& e) {
    throw LogicError(title_ + ": the declared params make no JSON schema: " + e.what());
  }
  return schema_text_;
}

const JsonSchema& ParamTable::schema(const void* defaults) const {
  const std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (!schema_)
    schema_ = std::make_shared<JsonSchema>(JsonSchema::parse(schema_text(defaults), title_));
  return *schema_;
}

std::string ParamTable::values_json(const void* object, bool with_required) const {
  auto required = [&](const std::string& path) {
    for (const auto& g : fields_)
      if (g.required && (g.path == path || path.rfind(g.path + ".", 0) == 0)) return true;
    return false;
  };
  ojson out = ojson::object();
  for (const auto& f : fields_) {
    if (f.group || (!with_required && required(f.path))) continue;
    ojson* cur = &out;
    std::string path = f.path;
    for (auto dot = path.find('.'); dot != std::string::npos; dot = path.find('.')) {
      cur = &(*cur)[path.substr(0, dot)];
      path = path.substr(dot + 1);
    }
    (*cur)[path] = ojson::parse(f.json(object));
  }
  return out.dump();
}

void ParamTable::read(void* object, const YAML::Node& params, const SourceLocation& where,
                      const void* defaults) const {
  const YAML::Node given =
      params.IsDefined() && !params.IsNull() ? params : YAML::Node(YAML::NodeType::Map);
  const YAML::Node full = schema(defaults).with_defaults(given);
  for (const auto& f : fields_) {
    if (f.group) continue;
    const YAML::Node node = at_path(full, f.path);
    if (!node.IsDefined()) continue;  // required and absent: only without validation
    try {
      f.read(object, node);
    } catch (const YAML::Exception&) {
      SourceLocation at = location_of(node, where.file);
      if (at.line == 0) at = where;
      throw InputError(
          at, "param '" + f.path + "' is not " +
                  (f.type.empty() ? std::string("of its declared type") : "a valid " + f.type));
    }
  }
}

// The reference tables.

namespace {

// A '|' would end the table cell; schema texts hold no line breaks.
std::string cell(std::string s) {
  for (auto at = s.find('|'); at != std::string::npos; at = s.find('|', at + 2)) s.insert(at, "\\");
  return s;
}

std::string type_of(const ojson& s) {
  if (s.contains("oneOf")) {
    std::string t;
    for (const auto& alt : s["oneOf"]) t += (t.empty() ? "" : " or ") + type_of(alt);
    return t;
  }
  const std::string t = s.value("type", std::string("any"));
  if (t == "array" && s.contains("items") && s["items"].is_object())
    return "array of " + type_of(s["items"]);
  if (t == "object" && s.contains("additionalProperties") && s["additionalProperties"].is_object())
    return "map of " + type_of(s["additionalProperties"]);
  return t;
}

std::string allowed_of(const ojson& s) {
  std::vector<std::string> parts;
  if (s.contains("enum")) {
    std::string e;
    for (const auto& v : s["enum"]) e += (e.empty() ? "" : ", ") + v.get<std::string>();
    parts.push_back(e);
  }
  const bool lo = s.contains("minimum"), xlo = s.contains("exclusiveMinimum"),
             hi = s.contains("maximum");
  if ((lo || xlo) && hi)
    parts.push_back((xlo ? "> " + s["exclusiveMinimum"].dump() : s["minimum"].dump()) + " to " +
                    s["maximum"].dump());
  else if (lo)
    parts.push_back(">= " + s["minimum"].dump());
  else if (xlo)
    parts.push_back("> " + s["exclusiveMinimum"].dump());
  else if (hi)
    parts.push_back("<= " + s["maximum"].dump());
  if (s.contains("minItems") && s.contains("maxItems") && s["minItems"] == s["maxItems"])
    parts.push_back(s["minItems"].dump() + " items");
  else {
    if (s.contains("minItems")) parts.push_back(">= " + s["minItems"].dump() + " items");
    if (s.contains("maxItems")) parts.push_back("<= " + s["maxItems"].dump() + " items");
  }
  if (s.contains("items") && s["items"].is_object() && s["items"].contains("minimum"))
    parts.push_back("items >= " + s["items"]["minimum"].dump());
  if (s.contains("minLength")) parts.push_back("non-empty");
  if (s.contains("pattern")) parts.push_back("`" + s["pattern"].get<std::string>() + "`");
  if (s.contains("format")) parts.push_back(s["format"].get<std::string>());
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : "; ") + p;
  return out;
}

void rows(const ojson& object, const std::string& prefix, std::string& out) {
  if (!object.contains("properties")) return;
  std::set<std::string> required;
  if (object.contains("required"))
    for (const auto& r : object["required"]) required.insert(r.get<std::string>());
  for (const auto& [key, s] : object["properties"].items()) {
    const std::string name = prefix + key;
    const std::string def = s.contains("default") ? "`" + s["default"].dump() + "`"
                            : required.count(key) ? "required"
                                                  : "";
    out += "| `" + name + "` | " + cell(type_of(s)) + " | " + cell(def) + " | " +
           cell(allowed_of(s)) + " | " + cell(s.value("description", std::string())) + " |\n";
    if (s.value("type", std::string()) == "object") rows(s, name + ".", out);
  }
}

}  // namespace

std::string params_reference(const std::vector<PluginInfo>& plugins) {
  std::string out =
      "# Plugin params\n\n"
      "Generated from each plugin's params declaration (`ilbert/params.hpp`) by\n"
      "`ilbert plugins --dump-params-doc docs/plugin-params.md`; a test checks that\n"
      "this file, the schemas in `schemas/plugins/` and the plugins' defaults agree.\n"
      "A nested param is written `group.name`; a value range is inclusive unless\n"
      "it says `>`.\n";
  std::vector<const PluginInfo*> sorted;
  for (const auto& p : plugins) sorted.push_back(&p);
  std::sort(sorted.begin(), sorted.end(),
            [](const PluginInfo* a, const PluginInfo* b) { return a->name < b->name; });
  for (const PluginInfo* p : sorted) {
    const ojson s = ojson::parse(p->params_schema, nullptr, false);
    out += "\n## " + p->name + " (" + kind_name(p->kind) + ")\n\n";
    if (s.is_discarded()) {
      out += "(the schema is no JSON)\n";
      continue;
    }
    if (s.contains("description")) out += s["description"].get<std::string>() + "\n\n";
    if (!s.contains("properties") || s["properties"].empty()) {
      out += "No params.\n";
      continue;
    }
    out += "| param | type | default | allowed | description |\n|---|---|---|---|---|\n";
    rows(s, "", out);
  }
  return out;
}

std::vector<std::string> params_disagreements(const PluginInfo& plugin) {
  std::vector<std::string> out;
  if (plugin.params_defaults.empty()) {
    out.push_back(plugin.name +
                  ": no params declaration (ILBERT_REGISTER_PLUGIN_PARAMS, ilbert/params.hpp)");
    return out;
  }
  const JsonSchema schema = JsonSchema::parse(plugin.params_schema, plugin.name);
  // The schema's defaults, as validation fills them into empty params.
  const YAML::Node filled = schema.with_defaults(YAML::Node(YAML::NodeType::Map));
  const ojson from_schema = ojson::parse(params_detail::yaml_json(filled));
  const ojson from_struct = ojson::parse(plugin.params_defaults);
  auto compare = [&](const ojson& a, const ojson& b, const std::string& path, auto&& self) -> void {
    if (a.is_object() && b.is_object()) {
      for (const auto& [k, v] : a.items()) {
        if (!b.contains(k))
          out.push_back(plugin.name + ": " + path + k +
                        " has a schema default but no struct field");
        else
          self(v, b[k], path + k + ".", self);
      }
      for (const auto& [k, v] : b.items())
        if (!a.contains(k) && !v.is_null())
          out.push_back(plugin.name + ": " + path + k + " is read into the struct (" + v.dump() +
                        ") but has no schema default");
      return;
    }
    // 1 and 1.0 are one value: numbers compare as numbers.
    if (a.is_number() && b.is_number() && a.get<double>() == b.get<double>()) return;
    if (a != b)
      out.push_back(plugin.name + ": " + path.substr(0, path.size() - 1) + ": schema default " +
                    a.dump() + ", struct default " + b.dump());
  };
  compare(from_schema, from_struct, "", compare);
  return out;
}

}  // namespace ilbert
