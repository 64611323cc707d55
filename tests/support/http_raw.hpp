// HTTP requests written byte for byte, for the web tests and the web
// benchmark (a library client would fix up what the tests break on
// purpose: Host, Content-Length, chunked bodies).
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <string>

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
/// added only if absent and `add_defaults`); waits `wait_ms` at most for
/// the answer.
inline Answer http(int port, const std::string& method, const std::string& path,
                   std::map<std::string, std::string> headers = {}, const std::string& body = "",
                   bool add_defaults = true, int wait_ms = 10000) {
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
  return parse_answer(s.receive(wait_ms));
}

/// One request on an open connection `s` (kept alive: no "Connection:
/// close"), Host and Content-Length added; the answer, read to its length.
inline Answer request_on(Socket& s, int port, const std::string& method, const std::string& path,
                         std::map<std::string, std::string> headers = {},
                         const std::string& body = "", int wait_ms = 10000) {
  headers.emplace("Host", "127.0.0.1:" + std::to_string(port));
  if (!body.empty() || method == "POST")
    headers.emplace("Content-Length", std::to_string(body.size()));
  std::string text = method + " " + path + " HTTP/1.1\r\n";
  for (const auto& [k, v] : headers) text += k + ": " + v + "\r\n";
  text += "\r\n" + body;
  if (!s.ok() || !s.send(text)) return {};
  return parse_answer(s.receive(wait_ms));
}

}  // namespace ilbert::test
