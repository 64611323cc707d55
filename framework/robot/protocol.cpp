#include "ilbert/robot_protocol.hpp"

#include <zmq.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>

#include "ilbert/schema.hpp"

namespace ilbert::net {

extern const char* const kRobotProtocolSchema;

using json = nlohmann::json;

namespace {

/// One schema per message definition: the definitions of the protocol file
/// under a root that refers to one of them.
const JsonSchema& schema_for(const std::string& def) {
  static std::mutex mutex;
  static std::map<std::string, JsonSchema> schemas;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = schemas.find(def);
  if (it != schemas.end()) return it->second;
  const json file = json::parse(kRobotProtocolSchema);
  if (!file["definitions"].contains(def))
    throw LogicError("robot protocol: no message definition '" + def + "'");
  json root = {{"$schema", file["$schema"]},
               {"definitions", file["definitions"]},
               {"allOf", json::array({{{"$ref", "#/definitions/" + def}}})}};
  return schemas.emplace(def, JsonSchema::parse(root.dump(), "robot protocol " + def))
      .first->second;
}

std::string shown_start(std::string_view text) {
  std::string shown(text.substr(0, 40));
  for (char& c : shown)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "'" + shown + (text.size() > 40 ? "...'" : "'");
}

}  // namespace

json parse_json(std::string_view text) {
  // Counted before parsing: a reply of 100,000 brackets must not reach any
  // recursive reader (nlohmann's destructor and writer, YAML, the schema).
  if (json_depth(text, kMaxMessageDepth) > kMaxMessageDepth)
    throw ProtocolError("nests deeper than " + std::to_string(kMaxMessageDepth) +
                        " levels of arrays and objects: " + shown_start(text));
  json msg = json::parse(text.begin(), text.end(), nullptr, false);
  if (msg.is_discarded() || !msg.is_object())
    throw ProtocolError("not a JSON object: " + shown_start(text));
  return msg;
}

json parse_message(std::string_view text, const std::string& def) {
  json msg = parse_json(text);
  check_text(text, {def});
  return msg;
}

void check_text(std::string_view text, const std::vector<std::string>& defs) {
  YAML::Node doc;
  try {
    doc = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw ProtocolError(std::string("not a message: ") + e.what());
  }
  for (const auto& def : defs) {
    auto errors = schema_for(def).validate(doc, "message");
    if (errors.empty()) continue;
    std::string what = def + " breaks the protocol schema:";
    for (size_t i = 0; i < errors.size() && i < 3; ++i) what += " " + errors[i].message() + ";";
    throw ProtocolError(what);
  }
}

std::string request_definition(const std::string& op) {
  if (op == "hello") return "request_hello";
  if (op == "reset") return "request_reset";
  if (op == "observe") return "request_observe";
  if (op == "start" || op == "status" || op == "halt") return "request_action";
  if (op == "follow") return "request_follow";
  if (op == "step") return "request_step";
  return "";
}

std::string address_problem(const std::string& address, bool bind) {
  const auto sep = address.find("://");
  if (sep == std::string::npos)
    return "'" + address + "' is not a ZeroMQ endpoint (tcp://HOST:PORT or ipc://PATH)";
  const std::string transport = address.substr(0, sep), rest = address.substr(sep + 3);
  if (transport == "ipc") {
    if (rest.empty()) return "'" + address + "' names no socket file (ipc://PATH)";
    if (rest.size() > 107)
      return "the ipc path of '" + address + "' is longer than 107 bytes (a Unix socket's limit)";
    return "";
  }
  // ZeroMQ's in-process transport: nothing in another process reaches it.
  if (transport == "inproc")
    return "'" + address +
           "' is reachable only inside this process; the robot side is another (tcp://HOST:PORT "
           "or ipc://PATH)";
  if (transport != "tcp")
    return "unknown transport '" + transport + "' in '" + address +
           "' (tcp://HOST:PORT or ipc://PATH)";
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size())
    return "'" + address + "' needs a host and a port (tcp://HOST:PORT)";
  const std::string host = rest.substr(0, colon), port = rest.substr(colon + 1);
  if (!bind && (host == "*" || port == "*"))
    return "'" + address + "': `*` can only be bound, not connected to";
  if (port == "*") return "";
  if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
      std::stol(port) < 1 || std::stol(port) > 65535)
    return "the port of '" + address + "' is not a number from 1 to 65535";
  return "";
}

const char* status_text(Status s) {
  switch (s) {
    case Status::Running:
      return "running";
    case Status::Success:
      return "success";
    case Status::Failure:
      return "failure";
    case Status::Idle:
      return "idle";
  }
  return "idle";
}

Status parse_status(const std::string& s) {
  if (s == "running") return Status::Running;
  if (s == "success") return Status::Success;
  if (s == "failure") return Status::Failure;
  if (s == "idle") return Status::Idle;
  throw ProtocolError("unknown status '" + s + "'");
}

json pose_to_json(const Pose& p) {
  if (!p.valid()) return nullptr;
  const auto& q = p.orientation;
  // A non-finite number becomes null in JSON, which the schema rejects: a
  // NaN never passes as a number.
  return json::array({p.position.x(), p.position.y(), p.position.z(), q.x(), q.y(), q.z(), q.w()});
}

Pose pose_from_json(const json& j) {
  Pose p;
  if (j.is_null()) return p;
  p.position = Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  p.orientation = Eigen::Quaterniond(j[6].get<double>(), j[3].get<double>(), j[4].get<double>(),
                                     j[5].get<double>());
  return p;
}

YAML::Node to_yaml(const json& j) { return YAML::Load(j.dump()); }

json from_yaml(const YAML::Node& y) {
  switch (y.Type()) {
    case YAML::NodeType::Map: {
      json o = json::object();
      for (const auto& kv : y) o[kv.first.as<std::string>()] = from_yaml(kv.second);
      return o;
    }
    case YAML::NodeType::Sequence: {
      json a = json::array();
      for (const auto& v : y) a.push_back(from_yaml(v));
      return a;
    }
    case YAML::NodeType::Scalar: {
      const std::string& s = y.Scalar();
      if (y.Tag() == "!") return s;  // quoted: a string whatever it looks like
      if (s == "true" || s == "True") return true;
      if (s == "false" || s == "False") return false;
      if (s == "~" || s == "null") return nullptr;
      char* end = nullptr;
      const long long i = std::strtoll(s.c_str(), &end, 10);
      if (!s.empty() && *end == '\0') return i;
      const double d = std::strtod(s.c_str(), &end);
      if (!s.empty() && *end == '\0') return d;
      return s;
    }
    default:
      return nullptr;
  }
}

json where_to_json(const SourceLocation& w) {
  return {{"file", w.file}, {"line", w.line}, {"column", w.column}};
}

SourceLocation where_from_json(const json& j) {
  SourceLocation w;
  if (!j.is_object()) return w;
  w.file = j.value("file", "");
  w.line = j.value("line", 0);
  w.column = j.value("column", 0);
  return w;
}

Socket::Socket(int type) {
  context_ = zmq_ctx_new();
  if (!context_) throw std::runtime_error(std::string("zmq context: ") + zmq_strerror(zmq_errno()));
  socket_ = zmq_socket(context_, type);
  if (!socket_) {
    zmq_ctx_term(context_);
    throw std::runtime_error(std::string("zmq socket: ") + zmq_strerror(zmq_errno()));
  }
  int linger = 0;
  zmq_setsockopt(socket_, ZMQ_LINGER, &linger, sizeof linger);
  if (type == ZMQ_REQ) {
    // After a request timed out the client must still be able to send a
    // halt; a late reply to the old request is then dropped by id.
    int on = 1;
    zmq_setsockopt(socket_, ZMQ_REQ_RELAXED, &on, sizeof on);
    zmq_setsockopt(socket_, ZMQ_REQ_CORRELATE, &on, sizeof on);
  }
}

Socket::~Socket() {
  if (socket_) zmq_close(socket_);
  if (context_) zmq_ctx_term(context_);
}

void Socket::connect(const std::string& address) {
  if (const std::string problem = address_problem(address, false); !problem.empty())
    throw InputError(problem);
  if (zmq_connect(socket_, address.c_str()) != 0)
    throw EnvironmentError("cannot connect to '" + address + "': " + zmq_strerror(zmq_errno()));
}

std::string Socket::bind(const std::string& address) {
  if (const std::string problem = address_problem(address, true); !problem.empty())
    throw InputError(problem);
  if (zmq_bind(socket_, address.c_str()) != 0) {
    const int e = zmq_errno();
    const std::string what = "cannot bind '" + address + "': " + zmq_strerror(e);
    // Not this machine's address, or one ZeroMQ cannot parse: the input.
    // In use, denied, out of descriptors: the environment, now.
    if (e == EINVAL || e == EPROTONOSUPPORT || e == ENOCOMPATPROTO || e == ENODEV ||
        e == EADDRNOTAVAIL || e == ENAMETOOLONG || e == ENOENT || e == ENOTDIR)
      throw InputError(what);
    throw EnvironmentError(what);
  }
  char endpoint[512];
  size_t size = sizeof endpoint;
  if (zmq_getsockopt(socket_, ZMQ_LAST_ENDPOINT, endpoint, &size) != 0) return address;
  return endpoint;
}

bool Socket::send(const std::string& text, int timeout_ms) {
  zmq_setsockopt(socket_, ZMQ_SNDTIMEO, &timeout_ms, sizeof timeout_ms);
  return zmq_send(socket_, text.data(), text.size(), 0) >= 0;
}

bool Socket::receive(std::string& out, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    zmq_pollitem_t item{socket_, 0, ZMQ_POLLIN, 0};
    const long left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    const int n = zmq_poll(&item, 1, std::max(0L, left));
    if (n > 0 && (item.revents & ZMQ_POLLIN)) break;
    if (n < 0 && zmq_errno() == EINTR && left > 0) continue;  // a signal is no timeout
    return false;
  }
  zmq_msg_t msg;
  zmq_msg_init(&msg);
  if (zmq_msg_recv(&msg, socket_, ZMQ_DONTWAIT) < 0) {
    zmq_msg_close(&msg);
    return false;
  }
  out.assign(static_cast<const char*>(zmq_msg_data(&msg)), zmq_msg_size(&msg));
  zmq_msg_close(&msg);
  return true;
}

bool Socket::receive_from(std::vector<std::string>& envelope, std::string& out, int timeout_ms) {
  // A REQ peer's request reaches a ROUTER as [routing id] ([request id] with
  // ZMQ_REQ_CORRELATE) [empty] [body]; the reply goes back with the same
  // envelope.
  std::vector<std::string> parts;
  if (!receive(out, timeout_ms)) return false;
  parts.push_back(out);
  for (;;) {
    int more = 0;
    size_t size = sizeof more;
    zmq_getsockopt(socket_, ZMQ_RCVMORE, &more, &size);
    if (!more) break;
    zmq_msg_t msg;
    zmq_msg_init(&msg);
    if (zmq_msg_recv(&msg, socket_, 0) < 0) {
      zmq_msg_close(&msg);
      return false;
    }
    parts.emplace_back(static_cast<const char*>(zmq_msg_data(&msg)), zmq_msg_size(&msg));
    zmq_msg_close(&msg);
  }
  if (parts.size() < 3 || !parts[parts.size() - 2].empty()) return false;  // not a REQ peer's
  out = std::move(parts.back());
  parts.pop_back();
  envelope = std::move(parts);
  return true;
}

bool Socket::send_to(const std::vector<std::string>& envelope, const std::string& text,
                     int timeout_ms) {
  zmq_setsockopt(socket_, ZMQ_SNDTIMEO, &timeout_ms, sizeof timeout_ms);
  for (const auto& part : envelope)
    if (zmq_send(socket_, part.data(), part.size(), ZMQ_SNDMORE) < 0) return false;
  return zmq_send(socket_, text.data(), text.size(), 0) >= 0;
}

void Socket::set_max_message(std::int64_t bytes) {
  zmq_setsockopt(socket_, ZMQ_MAXMSGSIZE, &bytes, sizeof bytes);
}

}  // namespace ilbert::net
