#include "request_guard.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <random>

namespace ilbert::web {

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool is_ipv4(const std::string& s) {
  in_addr a{};
  return inet_pton(AF_INET, s.c_str(), &a) == 1;
}

bool is_ipv6(const std::string& s) {
  in6_addr a{};
  return inet_pton(AF_INET6, s.c_str(), &a) == 1;
}

/// The name as it appears in a Host header: an IPv6 address in brackets.
std::string host_name(const std::string& host) {
  const std::string h = lower(host);
  return is_ipv6(h) ? "[" + h + "]" : h;
}

bool wildcard(const std::string& host) {
  return host.empty() || host == "0.0.0.0" || host == "::" || host == "[::]";
}

/// Whether a Host header names this server.
bool host_allowed(const GuardConfig& c, const std::string& value) {
  const std::string v = lower(value);
  std::string name, port;
  if (!v.empty() && v.front() == '[') {
    const auto close = v.find(']');
    if (close == std::string::npos) return false;
    name = v.substr(0, close + 1);
    const std::string rest = v.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') return false;
      port = rest.substr(1);
    }
    if (!is_ipv6(name.substr(1, name.size() - 2))) return false;
  } else {
    const auto colon = v.find(':');
    name = v.substr(0, colon);
    if (colon != std::string::npos) port = v.substr(colon + 1);
  }
  if (port.empty() ? c.port != 80 : port != std::to_string(c.port)) return false;
  if (name == "localhost" || name == "127.0.0.1" || name == "[::1]") return true;
  if (name == host_name(c.bound_host)) return true;
  // Listening on every address: any address of this machine, but no name
  // (a rebound name is a name; every request needs the token here anyway).
  return wildcard(c.bound_host) && !name.empty() && (is_ipv4(name) || name.front() == '[');
}

std::string cookie_value(const httplib::Request& req, const std::string& name) {
  const std::string cookies = req.get_header_value("Cookie");
  std::size_t at = 0;
  while (at < cookies.size()) {
    std::size_t end = cookies.find(';', at);
    if (end == std::string::npos) end = cookies.size();
    std::string part = cookies.substr(at, end - at);
    while (!part.empty() && part.front() == ' ') part.erase(0, 1);
    if (part.rfind(name + "=", 0) == 0) return part.substr(name.size() + 1);
    at = end + 1;
  }
  return {};
}

/// The token a request carries in a header: X-Ilbert-Token or Bearer.
std::string header_token(const httplib::Request& req) {
  if (req.has_header("X-Ilbert-Token")) return req.get_header_value("X-Ilbert-Token");
  const std::string auth = req.get_header_value("Authorization");
  if (auth.rfind("Bearer ", 0) == 0) return auth.substr(7);
  return {};
}

}  // namespace

std::string make_token() {
  std::random_device rd;  // the kernel's entropy
  static const char* hex = "0123456789abcdef";
  std::string t;
  for (int i = 0; i < 32; ++i) t += hex[rd() % 16];
  return t;
}

bool same_secret(const std::string& a, const std::string& b) {
  if (a.size() != b.size() || a.empty()) return false;
  unsigned char d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

std::optional<Refusal> check_request(const GuardConfig& c, const httplib::Request& req,
                                     bool& set_cookie) {
  set_cookie = false;
  // DNS rebinding: a page of another site whose name now points here.
  if (!req.has_header("Host")) return Refusal{403, "refused: the request has no Host header"};
  const std::string host = req.get_header_value("Host");
  if (req.get_header_value_count("Host") != 1 || !host_allowed(c, host))
    return Refusal{403, "refused: Host '" + host.substr(0, 100) + "' is not this server"};

  if (req.has_header("Content-Length")) {
    const std::string length = req.get_header_value("Content-Length");
    if (req.get_header_value_count("Content-Length") != 1 || length.empty() || length.size() > 18 ||
        length.find_first_not_of("0123456789") != std::string::npos)
      return Refusal{400, "Content-Length is not a number"};
    if (req.has_header("Transfer-Encoding"))
      return Refusal{400, "both Content-Length and Transfer-Encoding"};
    if (std::stoull(length) > c.max_body)
      return Refusal{413, "the request body is over " + std::to_string(c.max_body) + " bytes"};
  }
  if (req.has_header("Transfer-Encoding") &&
      lower(req.get_header_value("Transfer-Encoding")) != "chunked")
    return Refusal{400, "Transfer-Encoding other than chunked"};
  // A read has no body: one would be read before its route, unbounded in
  // time (the POST routes bound theirs, web_server.cpp).
  if ((req.method == "GET" || req.method == "HEAD") &&
      (req.has_header("Transfer-Encoding") ||
       (req.has_header("Content-Length") && req.get_header_value("Content-Length") != "0")))
    return Refusal{400, "a " + req.method + " request carries no body"};

  if (c.token_for_reads) {
    std::string given = header_token(req);
    if (given.empty() && req.has_param("token")) {
      given = req.get_param_value("token");
      set_cookie = true;
    }
    if (given.empty()) given = cookie_value(req, "ilbert_token");
    if (!same_secret(given, c.token)) {
      set_cookie = false;
      return Refusal{401, "a valid token is required (the one `ilbert serve` printed)"};
    }
  }

  if (req.method == "GET" || req.method == "HEAD") return std::nullopt;
  // Changes: only from the page itself.
  if (req.has_header("Origin")) {
    const std::string origin = req.get_header_value("Origin");
    if (origin == "null") return Refusal{403, "refused: Origin null"};
    if (lower(origin) != "http://" + lower(host))
      return Refusal{403, "refused: Origin '" + origin.substr(0, 100) + "' is not this server"};
  }
  if (!same_secret(header_token(req), c.token))
    return Refusal{403, "refused: the X-Ilbert-Token header is missing or wrong"};
  std::string type = lower(req.get_header_value("Content-Type"));
  type = type.substr(0, type.find(';'));
  while (!type.empty() && type.back() == ' ') type.pop_back();
  if (type != "application/json")
    return Refusal{403, "refused: Content-Type must be application/json"};
  return std::nullopt;
}

}  // namespace ilbert::web
