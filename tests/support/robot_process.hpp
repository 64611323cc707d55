// The robot side in another process for the net_backend tests: `ilbert
// serve-backend` started as a child, and the trash pipeline rewired to reach
// it through net_backend.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>

#include "ilbert/pipeline.hpp"

namespace ilbert::test {

/// `ilbert serve-backend PIPELINE --bind ADDRESS` as a child process; the
/// constructor returns once it listens. The destructor ends it (SIGCONT
/// first if the test stopped it, then SIGTERM) and reaps it.
class RobotProcess {
 public:
  RobotProcess(const std::filesystem::path& pipeline, const std::string& address);
  ~RobotProcess();
  RobotProcess(const RobotProcess&) = delete;
  RobotProcess& operator=(const RobotProcess&) = delete;

  pid_t pid() const { return pid_; }
  const std::string& endpoint() const { return endpoint_; }
  /// Sends `signal` (SIGKILL to kill, SIGSTOP to stall, SIGCONT to resume).
  void signal(int signal);

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  std::string endpoint_;
};

/// `sim` with stages.backend replaced by net_backend at `address`: the old
/// backend params become net_backend's `robot` params, and so do every
/// scenario's backend overrides. Its deadlines are generous (10 s a request
/// and a halt, 30 s the hello): they only bound a hang. Under a sanitizer on
/// a loaded machine a reply sent at once may arrive a second later, and a
/// late reply is a fault (the product's defaults, 1 s and 0.3 s, are for a
/// robot). `extra` is merged over these params (a test of a fault sets the
/// deadline it waits out).
Pipeline over_network(Pipeline sim, const std::string& address,
                      const YAML::Node& extra = YAML::Node(YAML::NodeType::Map));

}  // namespace ilbert::test
