// The web server under load (`make bench`, issue 26): GET /api/state while
// 200 pages hold (or try to open) event streams and 30 clients send one
// byte and then nothing. Target: every answer well within 100 ms. The
// streams beyond ServeOptions::max_streams are refused at once (503); the
// slow clients are dropped after the read timeout.
#include <benchmark/benchmark.h>
#include <stdlib.h>

#include <condition_variable>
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

void BM_WebStateUnderLoad(benchmark::State& state) {
  const std::filesystem::path source(ILBERT_SOURCE_DIR);
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(load_pipeline(source / "pipelines/trash_disposal.yaml", registry.get()),
                  *registry, quiet);
  std::string tmpl = (std::filesystem::temp_directory_path() / "ilbert-bench-web-XXXXXX").string();
  const std::filesystem::path dir = ::mkdtemp(tmpl.data());
  web::ServeOptions o;
  o.port = 0;
  o.model_dir = dir / "model";
  o.assets = source / "framework/web/assets";
  std::mutex mu;
  std::condition_variable cv;
  int port = 0;
  o.on_listening = [&](const std::string& url, const std::string&) {
    std::lock_guard lock(mu);
    port = std::stoi(url.substr(url.rfind(':') + 1));
    cv.notify_all();
  };
  std::thread server([&] { web::serve(session, o); });
  {
    std::unique_lock lock(mu);
    cv.wait(lock, [&] { return port > 0; });
  }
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
  double worst = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto a = test::http(port, "GET", "/api/state");
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    worst = std::max(worst, ms);
    if (a.status != 200) state.SkipWithError("GET /api/state failed");
  }
  state.counters["streams_open"] = streams;
  state.counters["worst_ms"] = worst;
  held.clear();
  web::stop_serving();
  server.join();
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_WebStateUnderLoad)->Unit(benchmark::kMillisecond)->Iterations(50);

}  // namespace
