// The web server's front door (docs/web.md, Security): `ilbert serve`
// accepts each connection itself and reads its request line and headers
// within bounds that cpp-httplib 0.11 does not keep (it stores any number
// of header lines: one client sending them at full speed grew the server
// by 1.4 GB in 8 s) -- at most FrontDoorOptions::max_head bytes, all of
// them within head_timeout_s, none missing for read_timeout_s -- and only
// then relays the request, bytes as they are, to cpp-httplib listening on a
// loopback port of its own (a new connection behind for every request, so
// the library never reads one request's leftovers as the next; a plain
// request answered with a success keeps the client's connection open).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <string>

namespace ilbert::web {

struct FrontDoorOptions {
  std::size_t max_head = 16 * 1024;   // request line and headers, bytes; more: 431
  int read_timeout_s = 5;             // nothing for this long before the head is whole: dropped
  int head_timeout_s = 10;            // the whole head within this; later: 408
  int write_timeout_s = 10;           // a client that takes nothing of the answer this long: closed
  std::size_t max_connections = 128;  // relayed at once; more are closed at once
  bool no_delay = true;               // TCP_NODELAY on both hops (false: the benchmark's before)
  /// A plain request answered with a success leaves its connection open
  /// for the next (each with the same bounds; idle for read_timeout_s:
  /// closed); false: one request per connection (the benchmark's before).
  bool keep_alive = true;
  int max_requests = 100;  // per connection
};

/// A listening TCP socket on `host`:`port` (0: any free port), its port in
/// `bound_port`. A port in use or denied is an EnvironmentError (exit 3), a
/// host that is not an address of this machine an InputError (exit 2).
int listen_on(const std::string& host, int port, int& bound_port);

class FrontDoor {
 public:
  /// Takes `listen_fd` (closed by the destructor); relays to 127.0.0.1:`inner_port`.
  FrontDoor(int listen_fd, int inner_port, FrontDoorOptions options);
  ~FrontDoor();
  FrontDoor(const FrontDoor&) = delete;
  FrontDoor& operator=(const FrontDoor&) = delete;

  /// Accepts until stop(), then waits for every relayed connection to end.
  void run();
  /// Ends run() and every connection within about 100 ms; any thread.
  void stop();

 private:
  void serve_connection(int client);
  /// One request of `client` (its first bytes may be in `next`, which gets
  /// those of the request after it); false if the connection ended.
  /// `reuse`: the connection carries another request.
  bool serve_request(int client, std::string& next, int served, bool& reuse);
  /// Relays one request to `inner` and its answer back; true if the
  /// connection may carry another.
  bool relay(int client, int inner, std::string& to_inner, std::size_t body_left, std::string& next,
             bool keep, int served);

  const int listen_fd_;
  const int inner_port_;
  const FrontDoorOptions options_;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::condition_variable cv_;
  std::size_t active_ = 0;  // connections being served (each on its own thread)
};

}  // namespace ilbert::web
