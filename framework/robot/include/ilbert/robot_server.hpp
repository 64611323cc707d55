// The robot side of the robot protocol: serves any Backend to one net_backend
// client at a time over a ZeroMQ ROUTER socket (REQ clients see a REP; the
// ROUTER tells the clients apart, so a session has one owner and another
// client is refused until the owner says bye or falls silent;
// docs/robot-protocol.md). The
// backend is made per hello by a factory (serve-backend's: the pipeline's
// stages.backend with the client's `robot` params merged in, bound to the
// client's actions).
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ilbert/backend.hpp"
#include "ilbert/robot_protocol.hpp"

namespace ilbert::net {

/// Makes the backend for one client session. Throws InputError for bad
/// params or actions (sent back to the client with their place).
using BackendFactory = std::function<std::shared_ptr<Backend>(
    const YAML::Node& robot_params, const std::vector<ActionSpec>& actions,
    const SourceLocation& where)>;

struct RobotServerOptions {
  std::string bind;  // ZeroMQ endpoint, e.g. tcp://127.0.0.1:5555, tcp://*:5555, ipc:///tmp/r
  /// An action still running when the client has been silent this long is
  /// halted: a client that died must not leave the robot moving.
  int watchdog_ms = 1000;
  std::string name = "ilbert serve-backend";  // reported in the hello reply
  /// A request longer than this is refused (an error reply naming the
  /// bound) before it is parsed; one longer than 16 times this drops the
  /// connection that sent it without reading it.
  std::size_t max_request_bytes = 1 << 20;
  /// The owner of the session (the client whose hello made it) keeps it
  /// until its bye or until it has been silent this long; meanwhile every
  /// other client is refused "busy".
  int owner_timeout_ms = 60000;
};

class RobotServer {
 public:
  RobotServer(BackendFactory factory, RobotServerOptions options);
  ~RobotServer();

  /// Binds; returns the endpoint (a tcp port `*` resolved).
  std::string bind();
  /// Answers requests until `stop` becomes true (checked every 100 ms).
  void serve(const std::atomic<bool>& stop);
  /// One request's reply (no socket): the protocol without the transport.
  /// `peer` tells the clients apart (the ROUTER's routing id).
  std::string handle(const std::string& request, const std::string& peer = "");
  long requests() const { return requests_; }

 private:
  nlohmann::json dispatch(const nlohmann::json& req);
  int action_index(const std::string& name) const;
  void watchdog();

  BackendFactory factory_;
  RobotServerOptions options_;
  std::unique_ptr<Socket> socket_;
  std::shared_ptr<Backend> backend_;
  std::vector<std::string> actions_;
  int running_ = -1;
  long requests_ = 0;
  std::int64_t last_request_ms_ = 0;  // the owner's last request, for the watchdog
  bool owned_ = false;                // a client said hello and not yet bye
  std::string owner_;                 // its routing id
};

}  // namespace ilbert::net
