#include "front_door.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <system_error>
#include <thread>
#include <vector>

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

namespace {

/// Lower-case ASCII.
std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// The values of header `name` (lower case) in `head` (request or status
/// line first, lines ending in CRLF).
std::vector<std::string> header_values(const std::string& head, const std::string& name) {
  std::vector<std::string> out;
  std::size_t at = head.find("\r\n");
  while (at != std::string::npos && at + 2 < head.size()) {
    const std::size_t from = at + 2;
    const std::size_t end = head.find("\r\n", from);
    const std::string line = head.substr(from, end == std::string::npos ? end : end - from);
    const std::size_t colon = line.find(':');
    if (colon != std::string::npos && lower(line.substr(0, colon)) == name) {
      std::size_t v = colon + 1;
      while (v < line.size() && (line[v] == ' ' || line[v] == '\t')) ++v;
      std::size_t e = line.size();
      while (e > v && (line[e - 1] == ' ' || line[e - 1] == '\t')) --e;
      out.push_back(line.substr(v, e - v));
    }
    at = end;
  }
  return out;
}

bool has_token(const std::vector<std::string>& values, const std::string& token) {
  for (const auto& v : values)
    if (lower(v).find(token) != std::string::npos) return true;
  return false;
}

/// Whether the connection may carry another request after the one whose
/// head is `head` (request line and headers, CRLF CRLF included), and the
/// length of its body. Only plain requests: HTTP/1.1, a body of one decimal
/// Content-Length (or none), no chunked body, no Expect, no Upgrade, no
/// "Connection: close". Anything else is relayed as the connection's last
/// request, bytes as they are, and the route's own checks refuse what is
/// wrong in it.
bool reusable_request(const std::string& head, std::size_t& body) {
  body = 0;
  const std::size_t line_end = head.find("\r\n");
  const std::string line = head.substr(0, line_end);
  if (line.size() < 9 || line.compare(line.size() - 9, 9, " HTTP/1.1") != 0) return false;
  if (!header_values(head, "transfer-encoding").empty() || !header_values(head, "expect").empty() ||
      !header_values(head, "upgrade").empty() ||
      has_token(header_values(head, "connection"), "close"))
    return false;
  const auto length = header_values(head, "content-length");
  if (length.size() > 1) return false;
  if (length.size() == 1) {
    const std::string& v = length.front();
    if (v.empty() || v.size() > 9 || v.find_first_not_of("0123456789") != std::string::npos)
      return false;
    body = static_cast<std::size_t>(std::stoul(v));
  }
  return true;
}

/// The response head `head` of the library (which closes every connection
/// after one answer) made the head of an answer on a kept-alive connection,
/// if the answer allows it: a success (a refusal may have left the body
/// unread: its bytes must never be read as the next request) whose end the
/// client can find (Content-Length or chunked). False: the connection ends
/// with this answer, sent as it is.
bool keep_alive_head(std::string& head, int timeout_s, int left) {
  if (head.size() < 12 || head.compare(0, 9, "HTTP/1.1 ") != 0 || head[9] != '2') return false;
  const bool framed = !header_values(head, "content-length").empty() ||
                      has_token(header_values(head, "transfer-encoding"), "chunked");
  if (!framed) return false;
  std::string out = head.substr(0, head.find("\r\n") + 2);
  std::size_t at = out.size();
  while (at < head.size()) {
    const std::size_t end = head.find("\r\n", at);
    if (end == std::string::npos || end == at) break;  // the blank line
    const std::string line = head.substr(at, end - at);
    const std::string name = lower(line.substr(0, line.find(':')));
    if (name != "connection" && name != "keep-alive") out += line + "\r\n";
    at = end + 2;
  }
  out += "Connection: keep-alive\r\nKeep-Alive: timeout=" + std::to_string(timeout_s) +
         ", max=" + std::to_string(left) + "\r\n\r\n";
  head = std::move(out);
  return true;
}

}  // namespace

void FrontDoor::serve_connection(int client) {
  // Bytes of the client's next request that came with the last one.
  std::string next;
  for (int served = 0;; ++served) {
    bool reuse = false;
    if (!serve_request(client, next, served, reuse) || !reuse) return;
  }
}

bool FrontDoor::serve_request(int client, std::string& next, int served, bool& reuse) {
  // The head: request line and headers, up to the blank line. Every
  // request of a connection gets the same bounds as its first; a kept-alive
  // connection with nothing more to say is closed after read_timeout_s.
  std::string head = std::move(next);
  next.clear();
  std::size_t end = head.find("\r\n\r\n");
  const auto start = Clock::now();
  auto last = start;
  while (end == std::string::npos) {
    if (head.size() > options_.max_head) break;
    if (stop_) return false;
    const auto now = Clock::now();
    if (now - start >= std::chrono::seconds(options_.head_timeout_s)) {
      refuse(client, 408, "Request Timeout",
             "the request line and headers did not arrive within " +
                 std::to_string(options_.head_timeout_s) + " s");
      return false;
    }
    if (now - last >= std::chrono::seconds(options_.read_timeout_s)) return false;  // dropped
    pollfd p{client, POLLIN, 0};
    if (::poll(&p, 1, kSliceMs) <= 0) continue;
    const std::size_t from = head.size() >= 3 ? head.size() - 3 : 0;
    const Read r = take(client, head);
    if (r == Read::End) return false;
    if (r == Read::Nothing) continue;
    last = Clock::now();
    end = head.find("\r\n\r\n", from);
  }
  if ((end == std::string::npos ? head.size() : end + 4) > options_.max_head) {
    refuse(client, 431, "Request Header Fields Too Large",
           "the request line and headers are over " + std::to_string(options_.max_head) + " bytes");
    return false;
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
    return false;
  }

  // A plain request's body is relayed up to its length, and what follows
  // is kept as the next request; any other is the connection's last and
  // everything the client sends goes on to the library.
  std::size_t body = 0;
  const bool keep = options_.keep_alive && served + 1 < options_.max_requests &&
                    reusable_request(head.substr(0, end + 4), body);
  std::string to_inner;
  std::size_t body_left = std::string::npos;  // npos: no bound (the last request)
  if (keep) {
    const std::size_t whole = end + 4 + body;
    if (head.size() > whole) next = head.substr(whole);
    to_inner = head.substr(0, std::min(whole, head.size()));
    body_left = whole - to_inner.size();
  } else {
    to_inner = std::move(head);
  }
  reuse = relay(client, inner, to_inner, body_left, next, keep, served);
  ::close(inner);
  return true;
}

bool FrontDoor::relay(int client, int inner, std::string& to_inner, std::size_t body_left,
                      std::string& next, bool keep, int served) {
  // The relay, bytes as they are, both ways. When the server behind stops
  // reading (it answered before the body was whole: 413, 408) nothing more
  // is read from the client; when it has answered and closed, the answer is
  // delivered and the connection closed -- or, for a plain request answered
  // with a success, kept for the next request (Connection: keep-alive in
  // the answer's head instead of the library's close).
  std::string to_client, answer_head;
  bool head_seen = !keep, reuse = false;
  bool client_reading = true, inner_reading = true, inner_taking = true, client_ended = false;
  bool inner_shut = false;
  auto delivered = Clock::now();  // when the client last took something
  while (!stop_) {
    if (!inner_reading && to_client.empty() && head_seen) break;  // answered and delivered
    if (!inner_reading && !head_seen) {  // closed before its head was whole: as it came
      to_client = std::move(answer_head);
      head_seen = true;
      continue;
    }
    if (to_client.empty()) delivered = Clock::now();
    if (Clock::now() - delivered > std::chrono::seconds(options_.write_timeout_s))
      return false;  // a client that stopped reading (a page in a frozen tab)
    if (!inner_taking) client_reading = false;
    const bool body_done = body_left == 0;
    if (client_ended && to_inner.empty() && !inner_shut && inner_taking) {
      ::shutdown(inner, SHUT_WR);  // the client is done sending
      inner_shut = true;
    }
    pollfd p[2] = {{client, 0, 0}, {inner, 0, 0}};
    // Past the body, what the client sends is its next request: kept (up
    // to one head's worth) while this one is answered.
    const bool room = body_done ? next.size() <= options_.max_head : to_inner.size() < kBuffered;
    if (client_reading && room) p[0].events |= POLLIN;
    if (!to_client.empty()) p[0].events |= POLLOUT;
    if (inner_reading && to_client.size() < kBuffered) p[1].events |= POLLIN;
    if (!to_inner.empty() && inner_taking) p[1].events |= POLLOUT;
    if (!inner_reading) p[1].fd = -1;  // closed: its hang-up would wake every poll
    if (::poll(p, 2, kSliceMs) <= 0) continue;
    if (p[1].revents & (POLLIN | POLLHUP | POLLERR)) {
      std::string& into = head_seen ? to_client : answer_head;
      if (inner_reading && take(inner, into) == Read::End) inner_reading = false;
      if (!inner_reading && (p[1].revents & POLLERR)) inner_taking = false;
      if (!head_seen) {
        const std::size_t cut = answer_head.find("\r\n\r\n");
        if (cut != std::string::npos || answer_head.size() > kBuffered) {
          std::string h = answer_head.substr(0, cut == std::string::npos ? 0 : cut + 4);
          if (cut != std::string::npos && !client_ended &&
              keep_alive_head(h, options_.read_timeout_s, options_.max_requests - served - 1)) {
            reuse = true;
            to_client = h + answer_head.substr(cut + 4);
          } else {
            to_client = std::move(answer_head);
          }
          answer_head.clear();
          head_seen = true;
        }
      }
    }
    if (p[0].revents & (POLLIN | POLLHUP | POLLERR)) {
      if (client_reading) {
        std::string& into = body_done ? next : to_inner;
        const std::size_t before = into.size();
        const Read r = take(client, into);
        if (r == Read::End) {
          client_reading = false;
          client_ended = true;
          reuse = false;
          if (p[0].revents & POLLERR) return false;  // reset: nobody to answer
        } else if (!body_done && body_left != std::string::npos) {
          // The body's last bytes may bring the next request's first.
          const std::size_t got = into.size() - before;
          if (got > body_left) {
            next.append(into, before + body_left, std::string::npos);
            into.resize(before + body_left);
          }
          body_left -= std::min(got, body_left);
        }
      } else if (p[0].revents & POLLERR) {
        return false;
      }
    }
    if (p[0].revents & POLLOUT) {
      const std::size_t before = to_client.size();
      if (!flush(client, to_client)) return false;  // the client is gone
      if (to_client.size() < before) delivered = Clock::now();
    }
    if ((p[1].revents & POLLOUT) && !flush(inner, to_inner)) {
      inner_taking = false;  // it answered without reading on
      to_inner.clear();
      reuse = false;
    }
  }
  return reuse && !stop_ && body_left == 0 && to_inner.empty();
}

}  // namespace ilbert::web
