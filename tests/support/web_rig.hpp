// An `ilbert serve` in this process for the web tests, and HTTP requests
// written byte for byte (a library client would fix up what the tests break
// on purpose: Host, Content-Length, chunked bodies).
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "support/trash_session.hpp"
#include "web_server.hpp"

namespace ilbert::test {

/// A connected socket to 127.0.0.1:port (closed when the object dies).
class Socket {
 public:
  explicit Socket(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
    timeval tv{5, 0};  // a send the server no longer reads fails instead of blocking
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  }
  ~Socket() {
    if (fd_ >= 0) ::close(fd_);
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  bool ok() const { return fd_ >= 0; }
  /// Sends all of `data`; false once the server has stopped taking it.
  bool send(const std::string& data) {
    std::size_t at = 0;
    while (at < data.size()) {
      const ssize_t n = ::send(fd_, data.data() + at, data.size() - at, MSG_NOSIGNAL);
      if (n <= 0) return false;
      at += static_cast<std::size_t>(n);
    }
    return true;
  }
  /// What arrives within `ms` (until the server closes, or `enough` bytes).
  std::string receive(int ms, std::size_t enough = 1 << 20) {
    std::string out;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (out.size() < enough) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            end - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) {
        closed_ = true;
        break;
      }
      out.append(buf, static_cast<std::size_t>(n));
      // One whole answer with a length: no need to wait for more.
      const auto head = out.find("\r\n\r\n");
      const auto cl = out.find("Content-Length: ");
      if (head != std::string::npos && cl != std::string::npos && cl < head &&
          out.size() >= head + 4 + std::stoul(out.substr(cl + 16)))
        break;
    }
    return out;
  }
  bool closed() const { return closed_; }

 private:
  int fd_ = -1;
  bool closed_ = false;
};

struct Answer {
  int status = 0;
  std::string head, body;
};

inline Answer parse_answer(const std::string& text) {
  Answer a;
  if (text.rfind("HTTP/1.1 ", 0) == 0) a.status = std::stoi(text.substr(9, 3));
  const auto cut = text.find("\r\n\r\n");
  a.head = text.substr(0, cut);
  if (cut != std::string::npos) a.body = text.substr(cut + 4);
  return a;
}

/// One request as written: `headers` verbatim (Host and Content-Length
/// added only if absent and `add_defaults`).
inline Answer http(int port, const std::string& method, const std::string& path,
                   std::map<std::string, std::string> headers = {}, const std::string& body = "",
                   bool add_defaults = true) {
  if (add_defaults) {
    headers.emplace("Host", "127.0.0.1:" + std::to_string(port));
    if (!body.empty() || method == "POST")
      headers.emplace("Content-Length", std::to_string(body.size()));
  }
  std::string text = method + " " + path + " HTTP/1.1\r\n";
  for (const auto& [k, v] : headers) text += k + ": " + v + "\r\n";
  text += "Connection: close\r\n\r\n" + body;
  Socket s(port);
  if (!s.ok() || !s.send(text)) return {};
  return parse_answer(s.receive(10000));
}

/// `ilbert serve` of the trash pipeline on a free loopback port, in a thread.
class WebServer {
 public:
  explicit WebServer(const std::filesystem::path& model_dir,
                     const std::function<void(web::ServeOptions&)>& tweak = {}) {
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
