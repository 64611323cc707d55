// The rules of `ilbert serve` that need no browser (docs/web.md, Security):
// who may send a change, which Host names are answered, body limits, event
// stream and thread bounds, and the model folder's lock. The same from a
// page of another origin in a real browser: tests/web/security.test.mjs.
#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <thread>
#include <vector>

#include "ilbert/session.hpp"
#include "support/test_util.hpp"
#include "support/web_rig.hpp"

namespace fs = std::filesystem;
using namespace ilbert;
using test::http;

namespace {

std::string error_of(const test::Answer& a) {
  const auto j = nlohmann::json::parse(a.body, nullptr, false);
  return j.is_object() && j.contains("error") ? j["error"].get<std::string>() : a.body;
}

}  // namespace

TEST_CASE("serve: a change needs the page's token, its Origin and JSON, on loopback too", "[web]") {
  test::TempDir dir("web-csrf");
  test::WebServer server(dir / "model");
  REQUIRE(server.port() > 0);
  const int port = server.port();
  REQUIRE(server.token().size() == 32);
  const std::string own = "http://127.0.0.1:" + std::to_string(port);

  // What a page of another site can send without a preflight: text/plain,
  // no custom header. Refused before the route runs (undo would say 409).
  for (const char* route : {"/api/learn", "/api/run", "/api/undo", "/api/demos/start"}) {
    INFO(route);
    auto a = http(port, "POST", route,
                  {{"Content-Type", "text/plain"}, {"Origin", "http://127.0.0.1:9"}}, "{}");
    CHECK(a.status == 403);
    a = http(port, "POST", route, {{"Content-Type", "text/plain"}}, "{}");
    CHECK(a.status == 403);
    CHECK_THAT(error_of(a), Catch::Contains("X-Ilbert-Token"));
    // A form post.
    a = http(port, "POST", route, {{"Content-Type", "application/x-www-form-urlencoded"}}, "a=1");
    CHECK(a.status == 403);
  }
  auto headers = server.page_headers();
  // Each proof alone is not enough.
  headers["Origin"] = "http://127.0.0.1:9";
  CHECK(http(port, "POST", "/api/undo", headers, "{}").status == 403);
  headers["Origin"] = "null";
  auto a = http(port, "POST", "/api/undo", headers, "{}");
  CHECK(a.status == 403);
  CHECK(error_of(a) == "refused: Origin null");
  headers = server.page_headers();
  headers["X-Ilbert-Token"] = std::string(32, '0');
  CHECK(http(port, "POST", "/api/undo", headers, "{}").status == 403);
  headers = server.page_headers();
  headers["Content-Type"] = "text/plain";
  a = http(port, "POST", "/api/undo", headers, "{}");
  CHECK(a.status == 403);
  CHECK(error_of(a) == "refused: Content-Type must be application/json");
  // The page's own request reaches the route (nothing to undo yet), with or
  // without Origin (a same-origin fetch may leave it out).
  a = http(port, "POST", "/api/undo", server.page_headers(), "{}");
  CHECK(a.status == 409);
  CHECK(error_of(a) == "undo: there is no model");
  headers = server.page_headers();
  headers.erase("Origin");
  headers.erase("X-Ilbert-Token");
  headers["Authorization"] = "Bearer " + server.token();
  CHECK(http(port, "POST", "/api/undo", headers, "{}").status == 409);

  // The page gets the token from the server (a page elsewhere cannot read it).
  a = http(port, "GET", "/");
  CHECK(a.status == 200);
  CHECK_THAT(a.body,
             Catch::Contains("<meta name=\"ilbert-token\" content=\"" + server.token() + "\">"));
}

TEST_CASE("serve: a Host that is not this server is refused, reads and streams included", "[web]") {
  test::TempDir dir("web-host");
  test::WebServer server(dir / "model");
  const int port = server.port();
  const std::string p = ":" + std::to_string(port);
  for (const std::string path :
       {"/api/state", "/api/history", "/api/events", "/api/scene.png", "/", "/app.js"}) {
    INFO(path);
    for (const std::string host :
         {"attacker.example" + p, std::string("attacker.example"), std::string("127.0.0.1:1"),
          "localhost.attacker.example" + p, "127.0.0.1" + p + "x"}) {
      INFO(host);
      auto a = http(port, "GET", path, {{"Host", host}});
      CHECK(a.status == 403);
      CHECK_THAT(error_of(a), Catch::StartsWith("refused: Host '"));
    }
  }
  auto none = http(port, "GET", "/api/state", {}, "", false);
  CHECK(none.status == 403);
  for (const std::string host : {"127.0.0.1" + p, "localhost" + p, "LOCALHOST" + p, "[::1]" + p})
    CHECK(http(port, "GET", "/api/state", {{"Host", host}}).status == 200);
}

TEST_CASE("serve: the scene picture is the simulator's state, a PNG that follows a reset",
          "[web][scene]") {
  test::TempDir dir("web-scene");
  test::WebServer server(dir / "model");
  const int port = server.port();
  auto decode = [](const test::Answer& a) {
    return cv::imdecode(std::vector<uchar>(a.body.begin(), a.body.end()), cv::IMREAD_COLOR);
  };
  auto first = http(port, "GET", "/api/scene.png?tick=0");
  REQUIRE(first.status == 200);
  CHECK_THAT(first.head, Catch::Contains("image/png"));
  CHECK_THAT(first.head, Catch::Contains("no-store"));
  const cv::Mat start = decode(first);
  REQUIRE(start.cols == 480);
  REQUIRE(start.rows == 360);
  // Two start states (the trash placed anew by the seed): two pictures.
  REQUIRE(http(port, "POST", "/api/reset", server.page_headers(), R"({"seed": 1})").status == 200);
  const cv::Mat one = decode(http(port, "GET", "/api/scene.png?tick=0&n=1"));
  REQUIRE(http(port, "POST", "/api/reset", server.page_headers(), R"({"seed": 2})").status == 200);
  const cv::Mat two = decode(http(port, "GET", "/api/scene.png?tick=0&n=2"));
  REQUIRE(one.size() == two.size());
  cv::Mat diff;
  cv::absdiff(one, two, diff);
  CHECK(cv::countNonZero(diff.reshape(1)) > 100);
  // The side view, and no other.
  const cv::Mat side = decode(http(port, "GET", "/api/scene.png?view=side"));
  CHECK(side.cols == 480);
  CHECK(side.rows == 200);
  auto bad = http(port, "GET", "/api/scene.png?view=top");
  CHECK(bad.status == 400);
  CHECK_THAT(bad.body, Catch::Contains("view is 'overview' or 'side'"));
}

TEST_CASE("serve: bodies are bounded and read strictly", "[web]") {
  test::TempDir dir("web-body");
  test::WebServer server(dir / "model");
  const int port = server.port();
  auto headers = server.page_headers();

  // A length that is not a number is not taken as 0.
  headers["Content-Length"] = "abc";
  auto a = http(port, "POST", "/api/pause", headers, "{\"paused\": true}");
  CHECK(a.status == 400);
  CHECK(error_of(a) == "Content-Length is not a number");
  headers["Content-Length"] = "-1";
  CHECK(http(port, "POST", "/api/pause", headers, "{}").status == 400);
  headers = server.page_headers();

  // A number beyond a double: our own message, not the parser's.
  a = http(port, "POST", "/api/run", headers, "{\"speed\": 1e400}");
  CHECK(a.status == 400);
  CHECK(error_of(a) == "the body holds a number beyond the range of a double");
  a = http(port, "POST", "/api/run", headers, std::string(5000, '[') + std::string(5000, ']'));
  CHECK(a.status == 400);
  CHECK(error_of(a) == "the body is nested deeper than 8 levels");

  // A small chunked body is read like any other...
  {
    test::Socket s(port);
    std::string req = "POST /api/pause HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                      "\r\nX-Ilbert-Token: " + server.token() +
                      "\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n";
    req += "10\r\n{\"paused\": true}\r\n0\r\n\r\n";
    REQUIRE(s.send(req));
    a = test::parse_answer(s.receive(30000));  // returns with the answer; 30 s bounds a hang
    CHECK(a.status == 409);
    CHECK(error_of(a) == "pause: no run is going on");
  }
  // ...and one over 64 KiB is refused after 64 KiB, not read to its end.
  {
    test::Socket s(port);
    REQUIRE(s.send("POST /api/pause HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                   "\r\nX-Ilbert-Token: " + server.token() +
                   "\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"));
    const std::string chunk = "10000\r\n" + std::string(0x10000, ' ') + "\r\n";
    // Read as it comes: the server's hang-up may reset the connection
    // before a late reader gets the answer.
    std::string answer;
    std::thread reader([&] { answer = s.receive(20000); });
    std::size_t sent = 0;
    while (sent < (100u << 20) && s.send(chunk)) sent += chunk.size();
    reader.join();
    a = test::parse_answer(answer);
    CHECK(sent < (32u << 20));  // what the socket buffers took before the server hung up
    CHECK(a.status == 413);
    CHECK(error_of(a) == "the request body is over 65536 bytes");
  }
  headers["Content-Length"] = std::to_string(1 << 20);
  CHECK(http(port, "POST", "/api/pause", headers, "", false).status == 403);  // no Host
  headers.emplace("Host", "127.0.0.1:" + std::to_string(port));
  CHECK(http(port, "POST", "/api/pause", headers, "", false).status == 413);
}

TEST_CASE("serve: the request line and headers are bounded in size and in time", "[web]") {
  test::TempDir dir("web-head");
  test::WebServer server(dir / "model", [](web::ServeOptions& o) { o.request_timeout_s = 2; });
  const int port = server.port();
  const std::string host = "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";
  // Header lines at full speed (they grew the server by 1.4 GB in 8 s):
  // refused once the head passes 16 KiB, and nothing more is read.
  {
    test::Socket s(port);
    REQUIRE(s.send("GET /api/state HTTP/1.1\r\n" + host));
    std::string lines;
    for (int i = 0; i < 1000; ++i)
      lines += "X-Flood-" + std::to_string(i) + ": " + std::string(200, 'b') + "\r\n";
    std::string answer;
    std::thread reader([&] { answer = s.receive(20000); });
    std::size_t sent = 0;
    while (sent < (40u << 20) && s.send(lines)) sent += lines.size();
    reader.join();
    const auto a = test::parse_answer(answer);
    CHECK(sent < (16u << 20));  // what the socket buffers took before the server hung up
    CHECK(a.status == 431);
    CHECK(error_of(a) == "the request line and headers are over 16384 bytes");
  }
  // A request line as long: the same.
  auto a = http(port, "GET", "/api/state?" + std::string(20000, 'q'));
  CHECK(a.status == 431);
  // Many headers within the bound are served.
  std::map<std::string, std::string> many;
  for (int i = 0; i < 100; ++i) many["X-Small-" + std::to_string(i)] = std::string(50, 's');
  CHECK(http(port, "GET", "/api/state", many).status == 200);
  // A head trickled in a byte at a time, each within the read timeout, meets
  // the request deadline (2 s here): a 408 naming it, which neither the read
  // timeout (a drop) nor the size bound (431) gives. The 60 s only bound a
  // server that reads on: when the 408 comes is the scheduler's on a loaded
  // machine, so it is not timed.
  {
    test::Socket s(port);
    REQUIRE(s.send("GET /api/state HTTP/1.1\r\n" + host + "X-Slow: "));
    const auto t0 = std::chrono::steady_clock::now();
    std::string answer;
    while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
      if (!s.send("a")) break;
      answer += s.receive(300);
      if (!answer.empty() || s.closed()) break;
    }
    a = test::parse_answer(answer + s.receive(10000));
    CHECK(a.status == 408);
    CHECK(error_of(a) == "the request line and headers did not arrive within 2 s");
  }
}

TEST_CASE("serve: a connection carries more than one plain request, with the same bounds",
          "[web]") {
  test::TempDir dir("web-keep-alive");
  test::WebServer server(dir / "model", [](web::ServeOptions& o) {
    o.request_timeout_s = 2;
    o.read_timeout_s = 1;
  });
  const int port = server.port();
  const std::string host = "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";
  const std::string get_state = "GET /api/state HTTP/1.1\r\n" + host + "\r\n";
  auto page = server.page_headers();
  {
    // GETs and a change, one after another on one connection.
    test::Socket s(port);
    for (int i = 0; i < 3; ++i) {
      const auto a = test::request_on(s, port, "GET", "/api/state");
      CHECK(a.status == 200);
      CHECK_THAT(a.head, Catch::Contains("Connection: keep-alive"));
      CHECK_FALSE(s.closed());
    }
    auto a = test::request_on(s, port, "POST", "/api/demos/start", page, "{\"profile\": \"\"}");
    CHECK(a.status == 200);
    CHECK_FALSE(s.closed());
    // Two requests in one write (pipelined): the body ends at its length,
    // the next request is the next request.
    REQUIRE(s.send("POST /api/demos/start HTTP/1.1\r\n" + host +
                   "X-Ilbert-Token: " + server.token() +
                   "\r\nContent-Type: application/json\r\nContent-Length: 15\r\n\r\n"
                   "{\"profile\": \"\"}" +
                   get_state));
    std::string both = s.receive(10000);
    CHECK(test::parse_answer(both).status == 200);
    const auto second = both.find("HTTP/1.1 ", 1);
    if (second == std::string::npos) both += s.receive(10000);
    REQUIRE(both.find("HTTP/1.1 ", 1) != std::string::npos);
    a = test::parse_answer(both.substr(both.find("HTTP/1.1 ", 1)));
    CHECK(a.status == 200);
    CHECK_THAT(a.body, Catch::Contains("\"pipeline\""));
    // An idle kept-alive connection is closed after the read timeout.
    const auto t0 = std::chrono::steady_clock::now();
    s.receive(30000);
    CHECK(s.closed());
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20));
  }
  {
    // A refusal ends the connection: the body it did not read is never
    // read as the next request.
    test::Socket s(port);
    REQUIRE(test::request_on(s, port, "GET", "/api/state").status == 200);
    auto a = test::request_on(s, port, "POST", "/api/undo", {{"Content-Type", "text/plain"}},
                              "GET /api/state HTTP/1.1\r\n" + host + "\r\n");
    CHECK(a.status == 403);
    CHECK_THAT(a.head, Catch::Contains("Connection: close"));
    s.receive(5000);
    CHECK(s.closed());
    // So does an answer that is no success (the route read the body, but
    // the rule is simple), and a client that asks for it.
    test::Socket t(port);
    a = test::request_on(t, port, "POST", "/api/run", page, "{\"speed\": 1e400}");
    CHECK(a.status == 400);
    t.receive(5000);
    CHECK(t.closed());
    test::Socket u(port);
    a = test::request_on(u, port, "GET", "/api/state", {{"Connection", "close"}});
    CHECK(a.status == 200);
    u.receive(5000);
    CHECK(u.closed());
  }
  {
    // The second request's head has the first's bounds: over 16 KiB is
    // 431, a trickled one 408 at the deadline.
    test::Socket s(port);
    REQUIRE(test::request_on(s, port, "GET", "/api/state").status == 200);
    auto a = test::request_on(s, port, "GET", "/api/state?" + std::string(20000, 'q'));
    CHECK(a.status == 431);
    test::Socket t(port);
    REQUIRE(test::request_on(t, port, "GET", "/api/state").status == 200);
    REQUIRE(t.send("GET /api/state HTTP/1.1\r\n" + host + "X-Slow: "));
    std::string answer;
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
      if (!t.send("a")) break;
      answer += t.receive(300);
      if (!answer.empty() || t.closed()) break;
    }
    a = test::parse_answer(answer + t.receive(10000));
    CHECK(a.status == 408);
  }
}

TEST_CASE("serve: 200 pages keep their event streams open with the defaults", "[web]") {
  test::TempDir dir("web-streams-200");
  test::WebServer server(dir / "model");
  const int port = server.port();
  const std::string get_events =
      "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n\r\n";
  std::vector<std::unique_ptr<test::Socket>> streams;
  int open = 0;
  for (int i = 0; i < 200; ++i) {
    streams.push_back(std::make_unique<test::Socket>(port));
    REQUIRE(streams.back()->send(get_events));
    open += test::parse_answer(streams.back()->receive(30000, 12)).status == 200;
  }
  CHECK(open == 200);
  for (int i = 0; i < 5; ++i) CHECK(http(port, "GET", "/api/state").status == 200);
}

TEST_CASE("serve: event streams are capped and the API answers beside them and slow clients",
          "[web]") {
  test::TempDir dir("web-streams");
  {
    // A read timeout far beyond http()'s 10 s wait for an answer: an API
    // held up by the slow clients below would not answer before they are
    // dropped, so its 200s need no clock (on a loaded machine one may take
    // a second).
    test::WebServer server(dir / "model", [](web::ServeOptions& o) {
      o.read_timeout_s = 60;
      o.max_streams = 32;  // the cap, met by 200 pages
    });
    const int port = server.port();
    const std::string get_events =
        "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n\r\n";
    std::vector<std::unique_ptr<test::Socket>> streams;
    int open = 0, refused = 0;
    for (int i = 0; i < 200; ++i) {
      streams.push_back(std::make_unique<test::Socket>(port));
      REQUIRE(streams.back()->send(get_events));
      const auto a = test::parse_answer(streams.back()->receive(30000, 12));
      open += a.status == 200;
      refused += a.status == 503;
    }
    CHECK(open == 32);  // the server's max_streams
    CHECK(refused == 168);
    // 30 clients that send one byte and then nothing.
    std::vector<std::unique_ptr<test::Socket>> slow;
    for (int i = 0; i < 30; ++i) {
      slow.push_back(std::make_unique<test::Socket>(port));
      REQUIRE(slow.back()->send("G"));
    }
    for (int i = 0; i < 5; ++i) CHECK(http(port, "GET", "/api/state").status == 200);
    // A closed stream frees its place (60 s only bound a place never freed).
    streams.front().reset();
    bool reopened = false;
    const auto t0 = std::chrono::steady_clock::now();
    while (!reopened && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
      test::Socket s(port);
      REQUIRE(s.send(get_events));
      reopened = test::parse_answer(s.receive(10000, 12)).status == 200;
      if (!reopened) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    CHECK(reopened);
  }
  // A client that sends nothing more is dropped after the read timeout: on a
  // server of its own (one serves at a time) with a short one, 2 s; the 60 s
  // only bound a server that keeps it.
  test::WebServer server(dir / "model", [](web::ServeOptions& o) { o.read_timeout_s = 2; });
  test::Socket silent(server.port());
  REQUIRE(silent.send("G"));
  silent.receive(60000);
  CHECK(silent.closed());
}

TEST_CASE("serve: trickling clients do not hold the API; a trickled body meets a deadline",
          "[web]") {
  test::TempDir dir("web-trickle");
  test::WebServer server(dir / "model", [](web::ServeOptions& o) {
    o.read_timeout_s = 5;
    o.request_timeout_s = 2;
  });
  const int port = server.port();
  const std::string host = "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";
  // 30 clients trickling their headers and 30 their bodies, a byte each
  // 300 ms: always within the read timeout, never done.
  std::vector<std::unique_ptr<test::Socket>> headers, bodies;
  for (int i = 0; i < 30; ++i) {
    headers.push_back(std::make_unique<test::Socket>(port));
    REQUIRE(headers.back()->send("GET /api/state HTTP/1.1\r\n" + host + "X-Slow: "));
    bodies.push_back(std::make_unique<test::Socket>(port));
    REQUIRE(bodies.back()->send("POST /api/pause HTTP/1.1\r\n" + host +
                                "X-Ilbert-Token: " + server.token() +
                                "\r\nContent-Type: application/json\r\nContent-Length: 60000"
                                "\r\n\r\n"));
    // Paced, as clients come one after another (the front door listens with a backlog of 128).
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::atomic<bool> done{false};
  std::thread trickle([&] {
    while (!done) {
      for (auto& s : headers) s->send("a");
      for (auto& s : bodies) s->send(" ");
      for (auto& s : bodies) s->send(" ");
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
  });
  for (int i = 0; i < 5; ++i) CHECK(http(port, "GET", "/api/state").status == 200);
  // Each trickled body is refused at the deadline, not read on for hours
  // (the 30 s only bound that; receive returns with the answer).
  for (auto& s : bodies) {
    const auto a = test::parse_answer(s->receive(30000));
    CHECK(a.status == 408);
    CHECK(error_of(a) == "the request body did not arrive within 2 s");
  }
  done = true;
  trickle.join();
  // A read with a body is refused before the body is read.
  auto a = http(port, "GET", "/api/state", {{"Content-Length", "10"}}, "0123456789");
  CHECK(a.status == 400);
  CHECK(error_of(a) == "a GET request carries no body");
}

TEST_CASE("serve: an unknown demonstration profile is refused at Start", "[web]") {
  test::TempDir dir("web-profile");
  test::WebServer server(dir / "model");
  const int port = server.port();
  auto a = http(port, "POST", "/api/demos/start", server.page_headers(),
                "{\"profile\": \"no_such_profile\"}");
  CHECK(a.status == 400);
  CHECK_THAT(error_of(a), Catch::Contains("unknown profile 'no_such_profile'"));
  a = http(port, "POST", "/api/demos/stop", server.page_headers(), "{}");
  CHECK(a.status == 409);
  CHECK_THAT(error_of(a), Catch::Contains("press Start"));
  // A known one: Start makes it, Stop adds it.
  CHECK(http(port, "POST", "/api/demos/start", server.page_headers(), "{\"profile\": \"careful\"}")
            .status == 200);
  CHECK(nlohmann::json::parse(http(port, "GET", "/api/demos").body).empty());
  a = http(port, "POST", "/api/demos/stop", server.page_headers(), "{}");
  CHECK(a.status == 200);
  CHECK(nlohmann::json::parse(a.body)["id"] == "demo_1");
  CHECK(nlohmann::json::parse(http(port, "GET", "/api/demos").body).size() == 1);
}

TEST_CASE("serve holds the model folder: execute and a second serve on it exit 3", "[web][cli]") {
  test::TempDir dir("web-lock");
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  REQUIRE(
      test::run_cli("run " + pipeline + " --no-teacher --out " + dir.path().string()).exit_code ==
      0);
  test::WebServer server(dir / "model");
  REQUIRE(server.port() > 0);
  auto r =
      test::run_cli("execute " + pipeline + " --no-teacher --model " + (dir / "model").string());
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.err, Catch::Contains("is changing this model folder"));
  r = test::run_cli("serve " + pipeline + " --port 0 --model " + (dir / "model").string());
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.err, Catch::Contains("is changing this model folder; stop that one first"));
}

TEST_CASE("serve: a port in use is the environment (exit 3), another machine's address bad input",
          "[web][cli]") {
  test::TempDir dir("web-listen");
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  test::WebServer server(dir / "model");
  REQUIRE(server.port() > 0);
  // `timeout`: a server that did listen would never exit (generous: it only
  // bounds that hang, a loaded machine may start the command slowly).
  auto r = test::run_cli("serve " + pipeline + " --model " + (dir / "other").string() + " --port " +
                             std::to_string(server.port()),
                         "timeout 120");
  INFO(r.err);
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.err, Catch::Contains("cannot listen on 127.0.0.1:" + std::to_string(server.port()) +
                                    ": the port is in use"));
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  r = test::run_cli("serve " + pipeline + " --model " + (dir / "third").string() +
                        " --host 10.254.254.254 --port 0",
                    "timeout 120");
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("cannot listen on 10.254.254.254 (not an address of this "
                                    "machine)"));
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}
