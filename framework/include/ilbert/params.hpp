// A plugin's params declared once: name, type, default, range or choices,
// description. From that one declaration come the JSON schema the kernel
// validates with (and `ilbert plugins --dump-schemas` writes), the typed
// struct the plugin configures itself from, and the reference tables in
// docs/plugin-params.md (`ilbert plugins --dump-params-doc`).
//
//   struct Settings {                          // the defaults are the struct's own
//     int knn_k = 5;
//     Decoder decoder = Decoder::Viterbi;
//   };
//   const ilbert::Params<Settings>& settings_params() {
//     static const auto p = ilbert::Params<Settings>("my_segmenter params")
//         .add("knn_k", &Settings::knn_k, "Neighbours.").min(1)
//         .choice("decoder", &Settings::decoder,
//                 {{"viterbi", Decoder::Viterbi}, {"argmax", Decoder::Argmax}}, "Decoding.");
//     return p;
//   }
//   // configure():  settings_ = settings_params().read(params, context.where);
//   ILBERT_REGISTER_PLUGIN_PARAMS(MySegmenter, "my_segmenter", "1.0.0", settings_params())
//
// A default is the value of the member in a default-constructed struct, so
// there is no second place to write it. A nested object is a group
// (`group("camera", ...)`, then fields "camera.width" ...). A param whose
// structure the plugin interprets itself (a list of rules, a map of
// profiles) is `raw`: its schema fragment and default are declared here and
// the struct holds the YAML node, marks (lines) kept, for the plugin's own
// errors.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "ilbert/error.hpp"

namespace ilbert {

class JsonSchema;

namespace params_detail {

/// `s` as a JSON string literal.
std::string quote(std::string_view s);
/// The shortest decimal text that reads back as `v`.
std::string number(double v);
/// A YAML node as JSON text, scalars typed as the schema validator types them.
std::string yaml_json(const YAML::Node& node);

template <class V, class = void>
struct Codec;  // a declared param of type V: its schema, JSON value and reader

template <>
struct Codec<bool> {
  static std::string schema(const std::string&) { return R"("type": "boolean")"; }
  static std::string json(bool v) { return v ? "true" : "false"; }
  static bool read(const YAML::Node& n) { return n.as<bool>(); }
};

template <class V>
struct Codec<V, std::enable_if_t<std::is_integral_v<V> && !std::is_same_v<V, bool>>> {
  static std::string schema(const std::string&) { return R"("type": "integer")"; }
  static std::string json(V v) { return std::to_string(v); }
  static V read(const YAML::Node& n) { return n.as<V>(); }
};

template <class V>
struct Codec<V, std::enable_if_t<std::is_floating_point_v<V>>> {
  static std::string schema(const std::string&) { return R"("type": "number")"; }
  static std::string json(V v) { return number(static_cast<double>(v)); }
  static V read(const YAML::Node& n) { return n.as<V>(); }
};

template <>
struct Codec<std::string> {
  static std::string schema(const std::string&) { return R"("type": "string")"; }
  static std::string json(const std::string& v) { return quote(v); }
  static std::string read(const YAML::Node& n) { return n.as<std::string>(); }
};

template <class E>
struct Codec<std::vector<E>> {
  // `items` holds the item constraints (", \"minimum\": 1").
  static std::string schema(const std::string& items) {
    return R"("type": "array", "items": {)" + Codec<E>::schema({}) + items + "}";
  }
  static std::string json(const std::vector<E>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Codec<E>::json(v[i]);
    return s + "]";
  }
  static std::vector<E> read(const YAML::Node& n) {
    std::vector<E> out;
    for (const auto& item : n) out.push_back(Codec<E>::read(item));
    return out;
  }
};

template <class E, std::size_t N>
struct Codec<std::array<E, N>> {
  static std::string schema(const std::string& items) {
    const std::string n = std::to_string(N);
    return R"("type": "array", "items": {)" + Codec<E>::schema({}) + items + R"(}, "minItems": )" +
           n + R"(, "maxItems": )" + n;
  }
  static std::string json(const std::array<E, N>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < N; ++i) s += (i ? ", " : "") + Codec<E>::json(v[i]);
    return s + "]";
  }
  static std::array<E, N> read(const YAML::Node& n) {
    std::array<E, N> out{};
    if (!n.IsSequence() || n.size() != N) throw YAML::BadConversion(n.Mark());
    for (std::size_t i = 0; i < N; ++i) out[i] = Codec<E>::read(n[i]);
    return out;
  }
};

template <class E>
struct Codec<std::map<std::string, E>> {
  static std::string schema(const std::string& items) {
    return R"("type": "object", "additionalProperties": {)" + Codec<E>::schema({}) + items + "}";
  }
  static std::string json(const std::map<std::string, E>& v) {
    std::string s = "{";
    for (const auto& [k, x] : v)
      s += (s.size() > 1 ? ", " : "") + quote(k) + ": " + Codec<E>::json(x);
    return s + "}";
  }
  static std::map<std::string, E> read(const YAML::Node& n) {
    std::map<std::string, E> out;
    for (const auto& kv : n) out[kv.first.as<std::string>()] = Codec<E>::read(kv.second);
    return out;
  }
};

/// A point [x, y, z].
template <>
struct Codec<Eigen::Vector3d> {
  static std::string schema(const std::string& items) {
    return Codec<std::array<double, 3>>::schema(items);
  }
  static std::string json(const Eigen::Vector3d& v) {
    return Codec<std::array<double, 3>>::json({v.x(), v.y(), v.z()});
  }
  static Eigen::Vector3d read(const YAML::Node& n) {
    const auto a = Codec<std::array<double, 3>>::read(n);
    return {a[0], a[1], a[2]};
  }
};

/// A rotation as [qx, qy, qz, qw], kept as written (the plugin normalises).
template <>
struct Codec<Eigen::Quaterniond> {
  static std::string schema(const std::string& items) {
    return Codec<std::array<double, 4>>::schema(items);
  }
  static std::string json(const Eigen::Quaterniond& q) {
    return Codec<std::array<double, 4>>::json({q.x(), q.y(), q.z(), q.w()});
  }
  static Eigen::Quaterniond read(const YAML::Node& n) {
    const auto a = Codec<std::array<double, 4>>::read(n);
    return Eigen::Quaterniond(a[3], a[0], a[1], a[2]);
  }
};

}  // namespace params_detail

/// A raw param's value: the YAML node, marks kept. Assigning rebinds (YAML::Node's
/// own operator= would write through into the node it refers to, which may
/// be the caller's params).
struct ParamNode {
  YAML::Node node;
  ParamNode() = default;
  ParamNode(const ParamNode& o) : node(o.node) {}
  ParamNode& operator=(const ParamNode& o) {
    node.reset(o.node);
    return *this;
  }
  const YAML::Node& operator*() const { return node; }
  const YAML::Node* operator->() const { return &node; }
};

/// One declared param (or group), without the struct's type.
struct ParamField {
  std::string path;  // "camera.width": member width of group camera
  std::string description;
  std::string type;  // "integer", "number", ... as the docs table shows it
  std::function<std::string(const std::string& items)> type_schema;
  std::vector<std::string> constraints;       // ", \"minimum\": 1" ...
  std::vector<std::string> item_constraints;  // inside "items"
  bool group = false;
  bool raw = false;
  bool required = false;                               // no default: the user must give it
  std::string raw_default;                             // raw: the declared default, JSON
  std::function<std::string(const void*)> json;        // the member of a struct, as JSON
  std::function<void(void*, const YAML::Node&)> read;  // into the member of a struct
};

/// The type-free half of Params<T>: schema text, reading and values from the
/// fields and a struct passed as void*.
class ParamTable {
 public:
  ParamTable(std::string title, std::string description);
  ~ParamTable();
  ParamTable(const ParamTable&);
  ParamTable& operator=(const ParamTable&) = delete;

  ParamField& push(ParamField f);
  ParamField& last();
  /// The JSON schema (draft 7), defaults from `defaults` (a default struct).
  /// Throws LogicError on a declaration that is not well formed (a field in
  /// an undeclared group, a raw fragment that is no JSON object).
  const std::string& schema_text(const void* defaults) const;
  const JsonSchema& schema(const void* defaults) const;
  /// Every declared value of `object` as one JSON object (groups nested);
  /// `with_required` false leaves out the params without a default.
  std::string values_json(const void* object, bool with_required = true) const;
  /// Fills `object` from `params` (schema defaults filled in first, so raw
  /// params get their items' defaults). A value the declared type cannot
  /// hold is an InputError at its line in `where.file`.
  void read(void* object, const YAML::Node& params, const SourceLocation& where,
            const void* defaults) const;
  const std::vector<ParamField>& fields() const { return fields_; }
  /// Guards the texts made on first use: plugins configure in parallel.
  std::recursive_mutex& mutex() const { return mutex_; }

 private:
  std::string title_, description_;
  std::vector<ParamField> fields_;
  mutable std::recursive_mutex mutex_;
  mutable std::string schema_text_;
  mutable std::shared_ptr<JsonSchema> schema_;
};

/// The declaration of a plugin's params as the struct T.
template <class T>
class Params {
 public:
  explicit Params(std::string title, std::string description = {})
      : table_(std::move(title), std::move(description)) {}

  /// A param held by `member` (bool, integers, floating point, std::string,
  /// std::vector, std::array, std::map<std::string, X> of those,
  /// Eigen::Vector3d as [x, y, z], Eigen::Quaterniond as [qx, qy, qz, qw]).
  template <class M>
  Params& add(std::string path, M T::*member, std::string description) {
    return add(
        std::move(path), [member](T& t) -> M& { return t.*member; }, std::move(description));
  }
  /// A param held by `member` of the struct `outer` (a group's member).
  template <class O, class M>
  Params& add(std::string path, O T::*outer, M O::*member, std::string description) {
    return add(
        std::move(path), [outer, member](T& t) -> M& { return (t.*outer).*member; },
        std::move(description));
  }
  /// A param held where `get(T&)` points.
  template <class F, class = std::enable_if_t<std::is_invocable_v<F, T&>>>
  Params& add(std::string path, F get, std::string description) {
    using M = std::remove_reference_t<std::invoke_result_t<F, T&>>;
    using C = params_detail::Codec<M>;
    ParamField f;
    f.path = std::move(path);
    f.description = std::move(description);
    f.type = type_name<M>();
    f.type_schema = [](const std::string& items) { return C::schema(items); };
    f.json = [get](const void* o) {
      return C::json(get(*const_cast<T*>(static_cast<const T*>(o))));
    };
    f.read = [get](void* o, const YAML::Node& n) { get(*static_cast<T*>(o)) = C::read(n); };
    table_.push(std::move(f));
    return *this;
  }

  /// A string param with fixed choices, held as the enum (or other) value.
  template <class M>
  Params& choice(std::string path, M T::*member, std::vector<std::pair<std::string, M>> choices,
                 std::string description) {
    return choice(
        std::move(path), [member](T& t) -> M& { return t.*member; }, std::move(choices),
        std::move(description));
  }
  template <class O, class M>
  Params& choice(std::string path, O T::*outer, M O::*member,
                 std::vector<std::pair<std::string, M>> choices, std::string description) {
    return choice(
        std::move(path), [outer, member](T& t) -> M& { return (t.*outer).*member; },
        std::move(choices), std::move(description));
  }
  template <class F, class M = std::remove_reference_t<std::invoke_result_t<F, T&>>>
  Params& choice(std::string path, F get, std::vector<std::pair<std::string, M>> choices,
                 std::string description) {
    auto shared = std::make_shared<std::vector<std::pair<std::string, M>>>(std::move(choices));
    ParamField f;
    f.path = std::move(path);
    f.description = std::move(description);
    f.type = "string";
    std::string list;
    for (const auto& c : *shared)
      list += (list.empty() ? "" : ", ") + params_detail::quote(c.first);
    f.type_schema = [list](const std::string&) {
      return R"("type": "string", "enum": [)" + list + "]";
    };
    f.json = [get, shared](const void* o) {
      const M& v = get(*const_cast<T*>(static_cast<const T*>(o)));
      for (const auto& c : *shared)
        if (c.second == v) return params_detail::quote(c.first);
      return std::string("null");  // a value no choice names: the agreement test reports it
    };
    f.read = [get, shared](void* o, const YAML::Node& n) {
      const std::string s = n.as<std::string>();
      for (const auto& c : *shared)
        if (c.first == s) {
          get(*static_cast<T*>(o)) = c.second;
          return;
        }
      throw YAML::BadConversion(n.Mark());
    };
    table_.push(std::move(f));
    return *this;
  }

  /// A param the plugin interprets itself: `schema` is its JSON schema
  /// (an object, without description or default), `default_json` its default.
  Params& raw(std::string path, ParamNode T::*member, std::string schema, std::string default_json,
              std::string description) {
    ParamField f;
    f.path = std::move(path);
    f.description = std::move(description);
    f.raw = true;
    f.type = "";  // from the fragment
    f.raw_default = std::move(default_json);
    f.type_schema = [schema](const std::string&) { return schema; };
    f.json = [member](const void* o) {
      return params_detail::yaml_json((static_cast<const T*>(o)->*member).node);
    };
    f.read = [member](void* o, const YAML::Node& n) {
      (static_cast<T*>(o)->*member).node.reset(n);
    };
    table_.push(std::move(f));
    return *this;
  }

  /// A nested object of params ("camera"); its fields are "camera.NAME".
  Params& group(std::string path, std::string description) {
    ParamField f;
    f.path = std::move(path);
    f.description = std::move(description);
    f.type = "object";
    f.group = true;
    table_.push(std::move(f));
    return *this;
  }

  // Constraints of the param declared last.
  Params& min(double v) { return constrain("minimum", params_detail::number(v)); }
  Params& max(double v) { return constrain("maximum", params_detail::number(v)); }
  Params& above(double v) { return constrain("exclusiveMinimum", params_detail::number(v)); }
  Params& min_length(int n) { return constrain("minLength", std::to_string(n)); }
  Params& min_items(int n) { return constrain("minItems", std::to_string(n)); }
  Params& max_items(int n) { return constrain("maxItems", std::to_string(n)); }
  Params& pattern(const std::string& re) { return constrain("pattern", params_detail::quote(re)); }
  /// "path" (a file the plugin reads) or "file-name" (docs/plugins.md).
  Params& format(const std::string& f) { return constrain("format", params_detail::quote(f)); }
  /// Every item of an array (value of a map) at least `v`.
  Params& items_min(double v) {
    table_.last().item_constraints.push_back(R"(, "minimum": )" + params_detail::number(v));
    return *this;
  }
  /// No default: the user gives it (a group: and its required members).
  Params& required() {
    table_.last().required = true;
    return *this;
  }

  /// The params' JSON schema (what the manifest carries).
  const std::string& schema_text() const { return table_.schema_text(&defaults_); }
  const JsonSchema& schema() const { return table_.schema(&defaults_); }
  /// The values a plugin configured with no params starts from, as JSON:
  /// read back from an empty map, so the reader's way is the one checked.
  const std::string& defaults_text() const {
    const std::lock_guard<std::recursive_mutex> lock(table_.mutex());
    if (defaults_text_.empty()) defaults_text_ = table_.values_json(read_defaults(), false);
    return defaults_text_;
  }
  std::string values_json(const T& object) const { return table_.values_json(&object); }

  /// `params` as T: what is absent keeps its default. Errors at their line.
  T read(const YAML::Node& params, const SourceLocation& where) const {
    T out{};
    table_.read(&out, params, where, &defaults_);
    return out;
  }

  const ParamTable& table() const { return table_; }

 private:
  template <class M>
  static std::string type_name() {
    if constexpr (std::is_same_v<M, bool>)
      return "boolean";
    else if constexpr (std::is_integral_v<M>)
      return "integer";
    else if constexpr (std::is_floating_point_v<M>)
      return "number";
    else if constexpr (std::is_same_v<M, std::string>)
      return "string";
    else
      return "";  // arrays and maps: from the schema
  }
  Params& constrain(const char* key, const std::string& value) {
    table_.last().constraints.push_back(std::string(", \"") + key + "\": " + value);
    return *this;
  }
  const T* read_defaults() const {
    if (!read_defaults_)
      read_defaults_ = std::make_shared<T>(read(YAML::Node(YAML::NodeType::Map), {}));
    return read_defaults_.get();
  }

  ParamTable table_;
  T defaults_{};
  mutable std::string defaults_text_;
  mutable std::shared_ptr<T> read_defaults_;
};

}  // namespace ilbert
