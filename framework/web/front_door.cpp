#include "front_door.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <system_error>
#include <thread>

#include "ilbert/error.hpp"

namespace ilbert::web {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kSliceMs = 100;                 // how often a waiting connection looks at stop
constexpr std::size_t kBuffered = 64 * 1024;  // per direction, before reading pauses
constexpr std::size_t kReadChunk = 16 * 1024;

/// A one-line JSON refusal, then the connection is wound down: our side
/// shut, what the client still sends read and dropped for a moment (so the
/// answer is not lost to a reset), closed by the caller.
void refuse(int fd, int status, const char* reason, const std::string& error, bool linger = true) {
  const std::string body = "{\"error\":\"" + error + "\"}";
  const std::string text =
      "HTTP/1.1 " + std::to_string(status) + " " + reason +
      "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
      "\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n" + body;
  std::size_t at = 0;
  const auto until = Clock::now() + std::chrono::seconds(1);
  while (at < text.size() && Clock::now() < until) {
    pollfd p{fd, POLLOUT, 0};
    if (::poll(&p, 1, kSliceMs) <= 0) continue;
    const ssize_t n = ::send(fd, text.data() + at, text.size() - at, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n <= 0) return;
    at += static_cast<std::size_t>(n);
    if (!linger) return;
  }
  if (!linger) return;
  ::shutdown(fd, SHUT_WR);
  char sink[kReadChunk];
  std::size_t drained = 0;
  while (Clock::now() < until && drained < (1u << 20)) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, kSliceMs) <= 0) continue;
    const ssize_t n = ::recv(fd, sink, sizeof sink, MSG_DONTWAIT);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n <= 0) return;
    drained += static_cast<std::size_t>(n);
  }
}

/// Sends `to` what of `buffer` it takes now (and drops that part); false if `to` is gone.
bool flush(int to, std::string& buffer) {
  while (!buffer.empty()) {
    const ssize_t n = ::send(to, buffer.data(), buffer.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == EAGAIN) return true;
    if (n <= 0) return false;
    buffer.erase(0, static_cast<std::size_t>(n));
  }
  return true;
}

enum class Read { Data, Nothing, End };

/// Appends what `fd` has to `buffer`: Data, Nothing yet, or End (closed or failed).
Read take(int fd, std::string& buffer) {
  char chunk[kReadChunk];
  const ssize_t n = ::recv(fd, chunk, sizeof chunk, MSG_DONTWAIT);
  if (n > 0) {
    buffer.append(chunk, static_cast<std::size_t>(n));
    return Read::Data;
  }
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) return Read::Nothing;
  return Read::End;
}

}  // namespace

int listen_on(const std::string& host, int port, int& bound_port) {
  const std::string what =
      "serve: cannot listen on " + host + (port > 0 ? ":" + std::to_string(port) : "");
  std::string name = host;
  if (name.size() > 2 && name.front() == '[' && name.back() == ']')
    name = name.substr(1, name.size() - 2);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (::getaddrinfo(name.c_str(), std::to_string(port).c_str(), &hints, &found) != 0)
    throw InputError(what + " (not an address of this machine)");
  int err = EADDRNOTAVAIL;
  for (const addrinfo* a = found; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      err = errno;
      continue;
    }
    // SO_REUSEADDR only: SO_REUSEPORT would let a second server share the port.
    int yes = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, 128) == 0) {
      sockaddr_storage at{};
      socklen_t len = sizeof at;
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&at), &len);
      bound_port =
          ntohs(at.ss_family == AF_INET6 ? reinterpret_cast<const sockaddr_in6*>(&at)->sin6_port
                                         : reinterpret_cast<const sockaddr_in*>(&at)->sin_port);
      ::freeaddrinfo(found);
      return fd;
    }
    err = errno;
    ::close(fd);
    if (err == EADDRINUSE || err == EACCES) break;
  }
  ::freeaddrinfo(found);
  if (err == EADDRINUSE) throw EnvironmentError(what + ": the port is in use");
  if (err == EACCES || err == EPERM) throw EnvironmentError(what + ": permission denied");
  if (err == EMFILE || err == ENFILE || err == ENOBUFS || err == ENOMEM)
    throw EnvironmentError(what + ": " + std::generic_category().message(err));
  throw InputError(what + " (not an address of this machine)");
}

FrontDoor::FrontDoor(int listen_fd, int inner_port, FrontDoorOptions options)
    : listen_fd_(listen_fd), inner_port_(inner_port), options_(options) {}

FrontDoor::~FrontDoor() {
  stop();
  std::unique_lock lock(mu_);
  cv_.wait(lock, [&] { return active_ == 0; });
  ::close(listen_fd_);
}

// Every answer is small and written whole: Nagle's algorithm would hold
// its last segment until the peer's delayed ACK (some 40 ms) on both hops.
static void no_delay(int fd) {
  int yes = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
}

void FrontDoor::stop() { stop_ = true; }

void FrontDoor::run() {
  while (!stop_) {
    pollfd p{listen_fd_, POLLIN, 0};
    if (::poll(&p, 1, kSliceMs) <= 0) continue;
    const int client = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) {
      if (errno == EMFILE || errno == ENFILE)  // out of descriptors: let others finish
        std::this_thread::sleep_for(std::chrono::milliseconds(kSliceMs));
      continue;
    }
    if (options_.no_delay) no_delay(client);
    bool full;
    {
      std::lock_guard lock(mu_);
      full = active_ >= options_.max_connections;
      if (!full) ++active_;
    }
    if (full) {
      refuse(client, 503, "Service Unavailable",
             "too many connections (" + std::to_string(options_.max_connections) + ")", false);
      ::close(client);
      continue;
    }
    const auto done = [this, client] {
      ::close(client);
      std::lock_guard lock(mu_);
      --active_;
      cv_.notify_all();
    };
    try {
      std::thread([this, client, done] {
        serve_connection(client);
        done();
      }).detach();
    } catch (const std::system_error&) {  // no thread to be had: this one waits its turn
      done();
    }
  }
  std::unique_lock lock(mu_);
  cv_.wait(lock, [&] { return active_ == 0; });
}

void FrontDoor::serve_connection(int client) {
  // The head: request line and headers, up to the blank line.
  std::string head;
  std::size_t end = std::string::npos;
  const auto start = Clock::now();
  auto last = start;
  while (end == std::string::npos) {
    if (stop_) return;
    const auto now = Clock::now();
    if (now - start >= std::chrono::seconds(options_.head_timeout_s)) {
      refuse(client, 408, "Request Timeout",
             "the request line and headers did not arrive within " +
                 std::to_string(options_.head_timeout_s) + " s");
      return;
    }
    if (now - last >= std::chrono::seconds(options_.read_timeout_s)) return;  // silent: dropped
    pollfd p{client, POLLIN, 0};
    if (::poll(&p, 1, kSliceMs) <= 0) continue;
    const std::size_t from = head.size() >= 3 ? head.size() - 3 : 0;
    const Read r = take(client, head);
    if (r == Read::End) return;
    if (r == Read::Nothing) continue;
    last = Clock::now();
    end = head.find("\r\n\r\n", from);
    if ((end == std::string::npos ? head.size() : end + 4) > options_.max_head) {
      refuse(
          client, 431, "Request Header Fields Too Large",
          "the request line and headers are over " + std::to_string(options_.max_head) + " bytes");
      return;
    }
  }

  const int inner = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(inner_port_));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (inner >= 0 && options_.no_delay) no_delay(inner);
  if (inner < 0 || ::connect(inner, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    if (inner >= 0) ::close(inner);
    refuse(client, 503, "Service Unavailable", "the server is stopping");
    return;
  }

  // The relay, bytes as they are, both ways. When the server behind stops
  // reading (it answered before the body was whole: 413, 408) nothing more
  // is read from the client; when it has answered and closed, the answer is
  // delivered and the connection closed.
  std::string to_inner = std::move(head), to_client;
  bool client_reading = true, inner_reading = true, inner_taking = true, client_ended = false;
  bool inner_shut = false;
  auto delivered = Clock::now();  // when the client last took something
  while (!stop_) {
    if (!inner_reading && to_client.empty()) break;  // answered and delivered
    if (to_client.empty()) delivered = Clock::now();
    if (Clock::now() - delivered > std::chrono::seconds(options_.write_timeout_s))
      break;  // a client that stopped reading (a page in a frozen tab)
    if (!inner_taking) client_reading = false;
    if (client_ended && to_inner.empty() && !inner_shut && inner_taking) {
      ::shutdown(inner, SHUT_WR);  // the client is done sending
      inner_shut = true;
    }
    pollfd p[2] = {{client, 0, 0}, {inner, 0, 0}};
    if (client_reading && to_inner.size() < kBuffered) p[0].events |= POLLIN;
    if (!to_client.empty()) p[0].events |= POLLOUT;
    if (inner_reading && to_client.size() < kBuffered) p[1].events |= POLLIN;
    if (!to_inner.empty() && inner_taking) p[1].events |= POLLOUT;
    if (!inner_reading) p[1].fd = -1;  // closed: its hang-up would wake every poll
    if (::poll(p, 2, kSliceMs) <= 0) continue;
    if (p[1].revents & (POLLIN | POLLHUP | POLLERR)) {
      if (inner_reading && take(inner, to_client) == Read::End) inner_reading = false;
      if (!inner_reading && (p[1].revents & POLLERR)) inner_taking = false;
    }
    if (p[0].revents & (POLLIN | POLLHUP | POLLERR)) {
      if (client_reading) {
        const Read r = take(client, to_inner);
        if (r == Read::End) {
          client_reading = false;
          client_ended = true;
          if (p[0].revents & POLLERR) break;  // reset: nobody to answer
        }
      } else if (p[0].revents & POLLERR) {
        break;
      }
    }
    if (p[0].revents & POLLOUT) {
      const std::size_t before = to_client.size();
      if (!flush(client, to_client)) break;  // the client is gone
      if (to_client.size() < before) delivered = Clock::now();
    }
    if ((p[1].revents & POLLOUT) && !flush(inner, to_inner)) {
      inner_taking = false;  // it answered without reading on
      to_inner.clear();
    }
  }
  ::close(inner);
}

}  // namespace ilbert::web
