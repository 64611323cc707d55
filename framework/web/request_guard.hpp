// Who may talk to `ilbert serve` (docs/web.md, Security): the checks every
// request passes before a route sees it. The same rules on loopback and
// beyond it:
//   - Host must name this server (the bound address, localhost, 127.0.0.1 or
//     [::1], with its port): a DNS-rebound name of another site is refused,
//     reads and event streams included;
//   - a request that changes anything (any method but GET and HEAD) carries
//     the server's token in X-Ilbert-Token (or Authorization: Bearer), has
//     no Origin or this server's own one, and a JSON Content-Type; a page of
//     another site can send none of this without a CORS preflight, which is
//     never answered;
//   - bound beyond loopback, every request carries the token (also as
//     ?token= or the cookie that one sets);
//   - Content-Length is a decimal number within the body limit, and a GET or
//     HEAD carries no body.
#pragma once

#include <httplib.h>

#include <cstddef>
#include <optional>
#include <string>

namespace ilbert::web {

struct GuardConfig {
  std::string token;             // never empty
  bool token_for_reads = false;  // bound beyond loopback
  std::string bound_host;        // as listened on
  int port = 0;                  // as listened on
  std::size_t max_body = 64 * 1024;
};

struct Refusal {
  int status;
  std::string error;  // one line
};

/// Nothing if `req` may go on to its route; else the answer. `set_cookie` is
/// set when the token came in the query (the page's later requests then
/// carry it as a cookie).
std::optional<Refusal> check_request(const GuardConfig& config, const httplib::Request& req,
                                     bool& set_cookie);

/// 128 bits from the kernel's random source, as 32 hex digits.
std::string make_token();

/// Compares without an early exit, so timing tells nothing about the token.
bool same_secret(const std::string& a, const std::string& b);

}  // namespace ilbert::web
