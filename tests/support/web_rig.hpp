// An `ilbert serve` of the trash pipeline in this process, for the web tests.
#pragma once

#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "support/http_raw.hpp"
#include "support/trash_session.hpp"
#include "web_server.hpp"

namespace ilbert::test {

/// `ilbert serve` of the trash pipeline (or of `pipeline`) on a free
/// loopback port, in a thread.
class WebServer {
 public:
  explicit WebServer(const std::filesystem::path& model_dir,
                     const std::function<void(web::ServeOptions&)>& tweak = {},
                     const std::filesystem::path& pipeline = {})
      : trash_(pipeline.empty() ? source_dir() / "pipelines/trash_disposal.yaml" : pipeline) {
    options_.host = "127.0.0.1";
    options_.port = 0;
    options_.model_dir = model_dir;
    options_.assets = source_dir() / "framework" / "web" / "assets";
    options_.on_listening = [this](const std::string& url, const std::string& token) {
      std::lock_guard lock(mu_);
      port_ = std::stoi(url.substr(url.rfind(':') + 1));
      token_ = token;
      cv_.notify_all();
    };
    if (tweak) tweak(options_);
    thread_ = std::thread([this] {
      try {
        web::serve(trash_.session, options_);
      } catch (...) {
        std::lock_guard lock(mu_);
        error_ = std::current_exception();
        cv_.notify_all();
      }
    });
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, std::chrono::seconds(30), [&] { return port_ > 0 || error_; });
  }
  ~WebServer() {
    web::stop_serving();
    thread_.join();
  }
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  int port() const { return port_; }
  const std::string& token() const { return token_; }
  std::exception_ptr error() const { return error_; }
  Session& session() { return trash_.session; }
  /// The headers the page sends with a change.
  std::map<std::string, std::string> page_headers() const {
    return {{"X-Ilbert-Token", token_},
            {"Content-Type", "application/json"},
            {"Origin", "http://127.0.0.1:" + std::to_string(port_)}};
  }

 private:
  TrashSession trash_;
  web::ServeOptions options_;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  int port_ = 0;
  std::string token_;
  std::exception_ptr error_;
};

}  // namespace ilbert::test
