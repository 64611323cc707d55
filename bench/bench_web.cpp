// The web server under load (`make bench`, issue 26). First four 100 MB
// chunked uploads at once, each refused after 64 KiB (413; uploads_413
// counts them, 4 of 4; they carry the page's token, so the body limit
// refuses them, not the guard): target, the process's peak memory while
// they run (uploads_peak_rss_mb, server and clients) under 100 MB. Then
// GET /api/state while 200 pages hold event streams (all open:
// streams_open, within ServeOptions::max_streams), 30 clients send one byte
// and then nothing and 30 trickle their headers a byte a second: target,
// every answer well within 100 ms (worst_ms). load_peak_rss_mb is the peak
// under that load (each open stream holds two threads), idle_rss_mb the
// server before the first client.
#include <benchmark/benchmark.h>
#include <stdlib.h>

#include <atomic>

#include <condition_variable>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "ilbert/plugin_registry.hpp"
#include "ilbert/session.hpp"
#include "support/http_raw.hpp"
#include "web_server.hpp"

using namespace ilbert;

namespace {

/// VmRSS or VmHWM of this process from /proc/self/status, in MB.
double status_mb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stod(line.substr(key.size() + 1)) / 1024.0;
  return -1;
}

/// Starts a new peak for VmHWM (Linux: "5" to clear_refs resets it).
void reset_peak() { std::ofstream("/proc/self/clear_refs") << "5"; }

/// The trash pipeline served on a free port from a fresh model folder, as
/// both benchmarks serve it; stopped and cleaned up when it goes out of
/// scope. `no_delay`, `keep_alive`: ServeOptions'.
struct ServedTrash {
  std::unique_ptr<PluginRegistry> registry = PluginRegistry::discover();
  NoProgress quiet;
  std::filesystem::path dir;
  std::unique_ptr<Session> session;
  std::mutex mu;  // port and token, set once the server listens
  std::condition_variable cv;
  int port = 0;
  std::string token;
  std::thread server;

  explicit ServedTrash(bool no_delay = true, bool keep_alive = true) {
    const std::filesystem::path source(ILBERT_SOURCE_DIR);
    session = std::make_unique<Session>(
        load_pipeline(source / "pipelines/trash_disposal.yaml", registry.get()), *registry, quiet);
    std::string tmpl =
        (std::filesystem::temp_directory_path() / "ilbert-bench-web-XXXXXX").string();
    dir = ::mkdtemp(tmpl.data());
    web::ServeOptions o;
    o.port = 0;
    o.model_dir = dir / "model";
    o.assets = source / "framework/web/assets";
    o.no_delay = no_delay;
    o.keep_alive = keep_alive;
    o.on_listening = [&](const std::string& url, const std::string& t) {
      std::lock_guard lock(mu);
      token = t;
      port = std::stoi(url.substr(url.rfind(':') + 1));
      cv.notify_all();
    };
    server = std::thread([this, o] { web::serve(*session, o); });
    std::unique_lock lock(mu);
    cv.wait(lock, [&] { return port > 0; });
  }
  ~ServedTrash() {
    web::stop_serving();
    server.join();
    std::filesystem::remove_all(dir);
  }
};

void BM_WebStateUnderLoad(benchmark::State& state) {
  ServedTrash served;
  const int port = served.port;
  const std::string& token = served.token;
  // The server idle, then four 100 MB chunked uploads at once with the
  // page's token (so the body limit, not the guard, refuses them), each sent
  // until the server hangs up: the process's peak while they run.
  const double idle_mb = status_mb("VmRSS");
  reset_peak();
  std::atomic<int> refused_413{0};
  std::vector<std::thread> uploads;
  for (int i = 0; i < 4; ++i)
    uploads.emplace_back([port, &token, &refused_413] {
      test::Socket s(port);
      s.send("POST /api/pause HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
             "\r\nX-Ilbert-Token: " + token +
             "\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n");
      std::string answer;
      std::thread reader([&] { answer = s.receive(20000); });
      const std::string chunk = "10000\r\n" + std::string(0x10000, ' ') + "\r\n";
      for (std::size_t sent = 0; sent < (100u << 20) && s.send(chunk);) sent += chunk.size();
      reader.join();
      refused_413 += test::parse_answer(answer).status == 413;
    });
  for (auto& u : uploads) u.join();
  const double uploads_peak_mb = status_mb("VmHWM");
  // Then the load: 200 open event streams, 30 silent and 30 trickling clients.
  reset_peak();
  const std::string events =
      "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n\r\n";
  std::vector<std::unique_ptr<test::Socket>> held;
  int streams = 0;
  for (int i = 0; i < 200; ++i) {
    held.push_back(std::make_unique<test::Socket>(port));
    held.back()->send(events);
    streams += test::parse_answer(held.back()->receive(2000, 12)).status == 200;
  }
  for (int i = 0; i < 30; ++i) {
    held.push_back(std::make_unique<test::Socket>(port));
    held.back()->send("G");
  }
  std::vector<std::unique_ptr<test::Socket>> trickling;
  for (int i = 0; i < 30; ++i) {
    trickling.push_back(std::make_unique<test::Socket>(port));
    trickling.back()->send("GET /api/state HTTP/1.1\r\nX-Slow: ");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // one after another
  }
  std::atomic<bool> done{false};
  std::thread trickle([&] {
    while (!done) {
      for (auto& s : trickling) s->send("a");
      for (int i = 0; i < 10 && !done; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  double worst = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto a = test::http(port, "GET", "/api/state");
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    worst = std::max(worst, ms);
    if (a.status != 200) state.SkipWithError("GET /api/state failed");
  }
  done = true;
  trickle.join();
  const double load_peak_mb = status_mb("VmHWM");
  state.counters["streams_open"] = streams;
  state.counters["uploads_413"] = refused_413.load();
  state.counters["worst_ms"] = worst;
  state.counters["idle_rss_mb"] = idle_mb;
  state.counters["uploads_peak_rss_mb"] = uploads_peak_mb;
  state.counters["load_peak_rss_mb"] = load_peak_mb;
  held.clear();
  trickling.clear();
}
BENCHMARK(BM_WebStateUnderLoad)->Unit(benchmark::kMillisecond)->Iterations(50);

// GET /api/state of a learned model (the page's load and every reconnect)
// one after another on an idle server (issue 27: 41-48 ms were added on a
// kept-alive connection, the pattern of Nagle's algorithm against the
// client's delayed ACK; both hops now set TCP_NODELAY). Target: each
// answered within 10 ms (worst_ms) on a reused connection; state_kb is the
// answer's size. First arg: TCP_NODELAY (0: without, what it saves, in the
// same run). Second: 1 = every request on one kept-alive connection (the
// page's fetches), 0 = a new connection for each; on the server without
// keep-alive (its state before issue 27) the reused case is not possible
// (reused counts the requests that found their connection open).
void BM_WebStateIdle(benchmark::State& state) {
  const bool reuse = state.range(1) != 0;
  ServedTrash served(state.range(0) != 0);
  const int port = served.port;
  const std::string& token = served.token;
  const std::map<std::string, std::string> page{{"X-Ilbert-Token", token},
                                                {"Content-Type", "application/json"}};
  bool learned = true;
  for (int i = 0; i < 3; ++i) {
    learned = learned && test::http(port, "POST", "/api/demos/start", page, "{}").status == 200;
    learned = learned && test::http(port, "POST", "/api/demos/stop", page, "{}").status == 200;
  }
  learned = learned && test::http(port, "POST", "/api/learn", page, "{}").status == 200;
  if (!learned) state.SkipWithError("could not learn a model through the API");
  double worst = 0, bytes = 0;
  int reused = 0;
  std::unique_ptr<test::Socket> conn;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    test::Answer a;
    if (reuse) {
      const bool open = conn && !conn->closed();
      if (!open) conn = std::make_unique<test::Socket>(port);
      a = test::request_on(*conn, port, "GET", "/api/state");
      reused += open;
      // The server's last answer on a connection says so (after 100).
      if (a.head.find("Connection: close") != std::string::npos) conn.reset();
    } else {
      a = test::http(port, "GET", "/api/state");
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    worst = std::max(worst, ms);
    bytes = static_cast<double>(a.body.size());
    if (a.status != 200) state.SkipWithError("GET /api/state failed");
  }
  state.counters["worst_ms"] = worst;
  state.counters["state_kb"] = bytes / 1024.0;
  if (reuse) state.counters["reused"] = reused;
}
BENCHMARK(BM_WebStateIdle)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(200)
    ->ArgNames({"nodelay", "reuse"})
    ->Args({1, 1})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Args({0, 0});

}  // namespace
