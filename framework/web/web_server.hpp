// `ilbert serve`: the HTTP server of the web interface (docs/web.md). A JSON
// API over a WebSession, live updates as Server-Sent Events and the static
// pages from an asset folder. Loopback by default; who may send what is
// request_guard.hpp (the same rules on any address).
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>

#include "ilbert/session.hpp"

namespace ilbert::web {

struct ServeOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port
  std::filesystem::path model_dir;
  std::filesystem::path assets;  // the pages; empty = default_asset_dir()
  /// The server's secret: every change carries it (X-Ilbert-Token; the page
  /// gets it from index.html), and beyond loopback every request. serve()
  /// makes one if empty.
  std::string token;
  std::size_t max_body = 64 * 1024;  // bytes; larger requests get 413
  /// Open event streams (a page each); more get 503. Each holds a thread of
  /// the front door and one of the library's while its page is open: 200
  /// pages on one robot stay live, and the API keeps max_threads -
  /// max_streams connections beside them.
  std::size_t max_streams = 256;
  std::size_t max_threads = 320;  // connections served at once
  int read_timeout_s = 5;         // a client that sends nothing for this long is dropped
  /// A request body must arrive whole within this: one trickled in a byte at
  /// a time, each within read_timeout_s, would hold a thread for hours.
  int request_timeout_s = 10;
  /// TCP_NODELAY on every socket (docs/web.md); false only to measure
  /// what it saves (BM_WebStateIdle).
  bool no_delay = true;
  /// A connection carries more than one request (front_door.hpp: plain
  /// requests answered with a success); false only to measure what it
  /// saves (BM_WebStateIdle).
  bool keep_alive = true;
  /// Called once listening, with the address to open (token included).
  std::function<void(const std::string& url, const std::string& token)> on_listening;
};

/// The asset folder beside the executable: BIN/../share/ilbert/web.
std::filesystem::path default_asset_dir();

/// 127.0.0.0/8, ::1 and localhost.
bool is_loopback(const std::string& host);

/// Serves until stop_serving() (or SIGINT/SIGTERM, which the caller routes
/// there), holding the model folder's lock all along. Throws InputError if
/// it cannot listen or the folders are wrong, EnvironmentError if another
/// ilbert holds the folder.
void serve(Session& session, ServeOptions options);
void stop_serving();

}  // namespace ilbert::web
