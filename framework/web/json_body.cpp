#include "json_body.hpp"

#include "ilbert/json_depth.hpp"

#include <algorithm>
#include <cmath>

#include "http_error.hpp"

namespace ilbert::web {

JsonBody::JsonBody(const std::string& text, std::set<std::string> allowed) {
  // A body of ours is two levels deep.
  if (json_depth(text, 8) > 8) throw HttpError(400, "the body is nested deeper than 8 levels");
  try {
    j_ = nlohmann::json::parse(text.empty() ? std::string("{}") : text);
  } catch (const nlohmann::json::parse_error& e) {
    throw HttpError(400, "the body is not valid JSON (at byte " + std::to_string(e.byte) + ")");
  } catch (const nlohmann::json::out_of_range&) {  // 1e400: beyond a double
    throw HttpError(400, "the body holds a number beyond the range of a double");
  } catch (const nlohmann::json::exception&) {
    throw HttpError(400, "the body is not valid JSON");
  }
  if (!j_.is_object()) throw HttpError(400, "the body must be a JSON object");
  for (const auto& [k, v] : j_.items())
    if (!allowed.count(k)) throw HttpError(400, "unknown key '" + k + "'");
}

const nlohmann::json* JsonBody::get(const std::string& key) const {
  auto it = j_.find(key);
  return it == j_.end() ? nullptr : &*it;
}

void JsonBody::require(const std::string& key) const {
  if (!get(key)) throw HttpError(400, "'" + key + "' is required");
}

std::optional<std::string> JsonBody::text(const std::string& key, std::size_t max_length) const {
  const auto* v = get(key);
  if (!v) return std::nullopt;
  if (!v->is_string()) throw HttpError(400, "'" + key + "' must be a string");
  auto s = v->get<std::string>();
  if (s.size() > max_length)
    throw HttpError(400, "'" + key + "' is longer than " + std::to_string(max_length));
  return s;
}

std::optional<bool> JsonBody::boolean(const std::string& key) const {
  const auto* v = get(key);
  if (!v) return std::nullopt;
  if (!v->is_boolean()) throw HttpError(400, "'" + key + "' must be true or false");
  return v->get<bool>();
}

std::optional<long> JsonBody::integer(const std::string& key, long lo, long hi) const {
  const auto* v = get(key);
  if (!v) return std::nullopt;
  if (!v->is_number_integer()) throw HttpError(400, "'" + key + "' must be an integer");
  if (v->is_number_unsigned() && v->get<unsigned long long>() > static_cast<unsigned long long>(hi))
    throw HttpError(400, "'" + key + "' must be at most " + std::to_string(hi));
  const long n = v->get<long>();
  if (n < lo || n > hi)
    throw HttpError(
        400, "'" + key + "' must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return n;
}

std::optional<double> JsonBody::number(const std::string& key, double lo, double hi) const {
  const auto* v = get(key);
  if (!v) return std::nullopt;
  if (!v->is_number()) throw HttpError(400, "'" + key + "' must be a number");
  const double d = v->get<double>();
  if (!std::isfinite(d) || d < lo || d > hi) throw HttpError(400, "'" + key + "' is out of range");
  return d;
}

std::optional<std::vector<std::string>> JsonBody::texts(const std::string& key,
                                                        std::size_t max_items) const {
  const auto* v = get(key);
  if (!v) return std::nullopt;
  if (!v->is_array() || v->size() > max_items)
    throw HttpError(
        400, "'" + key + "' must be a list of at most " + std::to_string(max_items) + " strings");
  std::vector<std::string> out;
  for (const auto& e : *v) {
    if (!e.is_string() || e.get<std::string>().size() > 200)
      throw HttpError(400, "'" + key + "' must be a list of strings");
    out.push_back(e.get<std::string>());
  }
  return out;
}

}  // namespace ilbert::web
