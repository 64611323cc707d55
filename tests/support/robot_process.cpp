#include "support/robot_process.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <stdexcept>

namespace ilbert::test {

RobotProcess::RobotProcess(const std::filesystem::path& pipeline, const std::string& address) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    execl(ILBERT_CLI, ILBERT_CLI, "--quiet", "serve-backend", pipeline.c_str(), "--bind",
          address.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  out_ = fds[0];
  // A constructor that throws runs no destructor: end the child here, or it
  // would live on (and bind later, into a folder the test has removed).
  auto fail = [this](const std::string& why) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    close(out_);
    throw std::runtime_error(why);
  };
  // Its first stdout line: "listening on ENDPOINT". 120 s only bounds a hang:
  // a sanitized process on a loaded machine may take tens of seconds to start.
  std::string line;
  char c = 0;
  while (line.find('\n') == std::string::npos) {
    pollfd p{out_, POLLIN, 0};
    if (poll(&p, 1, 120000) <= 0 || read(out_, &c, 1) != 1)
      fail("serve-backend did not start listening: '" + line + "'");
    line += c;
  }
  const std::string prefix = "listening on ";
  if (line.rfind(prefix, 0) != 0) fail("serve-backend said '" + line + "'");
  endpoint_ = line.substr(prefix.size(), line.size() - prefix.size() - 1);
}

RobotProcess::~RobotProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGCONT);
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
  if (out_ >= 0) close(out_);
}

void RobotProcess::signal(int sig) {
  kill(pid_, sig);
  if (sig == SIGKILL) {
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
}

Pipeline over_network(Pipeline p, const std::string& address, const YAML::Node& extra) {
  StageSpec& stage = p.stages.at("backend");
  YAML::Node params(YAML::NodeType::Map);
  params["address"] = address;
  params["robot"] = stage.params && stage.params.IsMap() ? YAML::Clone(stage.params)
                                                         : YAML::Node(YAML::NodeType::Map);
  params["request_timeout_ms"] = 10000;
  params["hello_timeout_ms"] = 30000;
  params["halt_timeout_ms"] = 10000;
  stage.plugin = "net_backend";
  // reset, not =: the copied Pipeline shares its YAML nodes with `sim`.
  stage.params.reset(merge_yaml(params, extra));
  for (auto& s : p.scenarios) {
    if (!s.backend || s.backend.IsNull()) continue;
    YAML::Node o(YAML::NodeType::Map);
    o["robot"] = YAML::Clone(s.backend);
    s.backend.reset(o);
  }
  return p;
}

}  // namespace ilbert::test
