// The robot protocol, version 1 (docs/robot-protocol.md): one JSON object per
// ZeroMQ message, REQ/REP, every message validated against
// schemas/robot_protocol.schema.json. Shared by the client (net_backend) and
// the robot-side server (`ilbert serve-backend`).
#pragma once

#include <yaml-cpp/yaml.h>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "ilbert/error.hpp"
#include "ilbert/json_depth.hpp"
#include "ilbert/pose_track.hpp"
#include "ilbert/status.hpp"

namespace ilbert::net {

inline constexpr int kProtocolVersion = 1;
/// Arrays and objects nest at most this deep in a message; deeper is refused
/// before it is parsed (a deep message would overflow the stack of every
/// recursive reader, and a robot message never nests beyond 4).
inline constexpr int kMaxMessageDepth = 64;

/// A message that is not JSON, breaks the schema, or answers another request.
class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// ilbert::json_depth with the protocol's bound as the default limit.
inline int json_depth(std::string_view text, int limit = kMaxMessageDepth) {
  return ilbert::json_depth(text, limit);
}
/// Parses `text` as one JSON object nesting at most kMaxMessageDepth levels;
/// throws ProtocolError (quoting its start).
nlohmann::json parse_json(std::string_view text);
/// Parses `text` and validates it against `definitions/<def>` of the
/// protocol schema ("request", "reply_observe" ...). Throws ProtocolError
/// naming the first problems.
nlohmann::json parse_message(std::string_view text, const std::string& def);
/// Validates message text (already known to nest at most kMaxMessageDepth
/// levels: parse_json) against each of `defs`, reading it once. The text,
/// never a re-serialised copy: a reply is not written out again to check it.
void check_text(std::string_view text, const std::vector<std::string>& defs);
/// The definition of request `op`'s own fields ("request_action" for
/// start, status and halt), or "" for an op without any.
std::string request_definition(const std::string& op);

/// Why `address` is not a ZeroMQ endpoint ilbert can use, or "" if it is:
/// tcp://HOST:PORT (PORT 1 to 65535; `*` as HOST or PORT only when
/// `bind`), ipc://PATH (at most 107 bytes), inproc://NAME.
std::string address_problem(const std::string& address, bool bind);

/// "running", "success", "failure", "idle".
const char* status_text(Status s);
Status parse_status(const std::string& s);

/// [x, y, z, qx, qy, qz, qw], or null for a missing pose.
nlohmann::json pose_to_json(const Pose& p);
Pose pose_from_json(const nlohmann::json& j);

/// JSON (objects, arrays, numbers, strings) as YAML nodes, for plugin params.
YAML::Node to_yaml(const nlohmann::json& j);
nlohmann::json from_yaml(const YAML::Node& y);

nlohmann::json where_to_json(const SourceLocation& w);
SourceLocation where_from_json(const nlohmann::json& j);

/// A ZeroMQ context and socket with linger 0 (closing never blocks on
/// unsent messages to a dead peer). Throws std::runtime_error.
class Socket {
 public:
  /// `type`: ZMQ_REQ, ZMQ_REP or ZMQ_ROUTER.
  explicit Socket(int type);
  ~Socket();
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;

  void* raw() const { return socket_; }
  void connect(const std::string& address);
  /// Binds; returns the endpoint bound (a tcp port `*` resolved). Throws
  /// InputError for an address that cannot be this machine's (a malformed
  /// one, an unknown interface), EnvironmentError for one it cannot take
  /// now (in use, permission denied).
  std::string bind(const std::string& address);
  /// Sends one message; false if it could not be queued within timeout_ms.
  bool send(const std::string& text, int timeout_ms);
  /// Waits up to timeout_ms for one message; false on timeout.
  bool receive(std::string& out, int timeout_ms);
  /// ROUTER: waits up to timeout_ms for one request of a REQ peer; its
  /// `envelope` starts with the peer's routing id (one per connection).
  /// False on timeout.
  bool receive_from(std::vector<std::string>& envelope, std::string& out, int timeout_ms);
  /// ROUTER: sends a reply with the request's envelope (dropped if the peer
  /// has gone).
  bool send_to(const std::vector<std::string>& envelope, const std::string& text, int timeout_ms);
  /// Drops a message larger than `bytes` and the connection that sent it.
  void set_max_message(std::int64_t bytes);

 private:
  void* context_ = nullptr;
  void* socket_ = nullptr;
};

}  // namespace ilbert::net
