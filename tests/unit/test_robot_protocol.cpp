// The robot protocol's two halves in process (docs/robot-protocol.md):
// net_backend against a scripted robot side (a deeply nested reply, an error
// reply to halt, `idle` for a running action), and the robot-side server
// against scripted clients (the size bound, the session's owner, the
// watchdog while another client floods it, ids in error replies). The
// simulator behind a real `serve-backend` is test_net_backend.cpp's.
#include <time.h>
#include <zmq.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <fstream>
#include <functional>
#include <mutex>
#include <random>
#include <thread>

#include "ilbert/robot_protocol.hpp"
#include "ilbert/robot_server.hpp"
#include "ilbert/world.hpp"
#include "net_backend/client.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
using json = nlohmann::json;

namespace {

std::string ipc(const test::TempDir& dir, const std::string& name) {
  return "ipc://" + (dir / name).string();
}

/// A robot side that answers each request with `answer(request)`; it
/// remembers the ops it was sent.
class ScriptedRobot {
 public:
  using Answer = std::function<json(const json& request)>;
  ScriptedRobot(const std::string& address, Answer answer)
      : socket_(ZMQ_REP), answer_(std::move(answer)) {
    socket_.bind(address);
    thread_ = std::thread([this] { loop(); });
  }
  ~ScriptedRobot() {
    stop_ = true;
    thread_.join();
  }
  std::vector<std::string> ops() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return ops_;
  }
  /// Replies with this text instead of a JSON object (once).
  void reply_text_next(const std::string& op, std::string text) {
    std::lock_guard<std::mutex> lock(mutex_);
    raw_op_ = op;
    raw_ = std::move(text);
  }

 private:
  void loop() {
    while (!stop_) {
      std::string text;
      if (!socket_.receive(text, 50)) continue;
      const json req = json::parse(text);
      std::string reply;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ops_.push_back(req["op"]);
        if (!raw_op_.empty() && req["op"] == raw_op_) {
          raw_op_.clear();
          reply = raw_;
        }
      }
      if (reply.empty()) {
        json r = answer_(req);
        r["ilbert_robot"] = 1;
        r["id"] = req["id"];
        reply = r.dump();
      }
      socket_.send(reply, 10000);
    }
  }
  net::Socket socket_;
  Answer answer_;
  mutable std::mutex mutex_;
  std::vector<std::string> ops_;
  std::string raw_op_, raw_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// A well-behaved robot side; `status` answers `status_reply`, `halt` answers
/// `halt_error` as an error reply if it is set.
ScriptedRobot::Answer robot(std::string status_reply = "running", std::string halt_error = "") {
  return [=](const json& req) -> json {
    const std::string op = req["op"];
    if (op == "hello") return {{"backend", "scripted"}, {"time", 0.0}};
    if (op == "observe") {
      json poses = json::array(), stamps = json::array();
      for (size_t i = 0; i < req["entities"].size(); ++i) {
        poses.push_back({0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0});
        stamps.push_back(0.0);
      }
      return {{"time", 0.0}, {"poses", poses}, {"stamps", stamps}};
    }
    if (op == "start") return {{"status", "running"}, {"time", 0.0}};
    if (op == "status") return {{"status", status_reply}, {"time", 0.0}};
    if (op == "halt" && !halt_error.empty()) return {{"error", halt_error}};
    if (op == "facts") return {{"facts", json::array()}};
    return {{"time", 0.0}};
  };
}

/// Deadlines that only bound a hang: the scripted robot answers at once, but
/// on a loaded machine its thread may wait a second for a core, and a late
/// reply (a halt's included: "halt not confirmed") is a fault.
void generous_deadlines(YAML::Node& p) {
  p["request_timeout_ms"] = 10000;
  p["hello_timeout_ms"] = 10000;
  p["halt_timeout_ms"] = 10000;
}

/// net_backend configured for `address` with one action, "grab".
std::unique_ptr<net::NetBackend> client(const std::string& address) {
  YAML::Node p;
  p["address"] = address;
  generous_deadlines(p);
  p["max_pose_age_s"] = 0.5;
  p["robot"] = YAML::Node(YAML::NodeType::Map);
  auto b = std::make_unique<net::NetBackend>();
  PluginContext ctx;
  ctx.where = SourceLocation{"p.yaml", 3, 5};
  b->configure(p, ctx);
  ActionSpec grab;
  grab.name = "grab";
  grab.primitive = "grasp";
  b->bind_actions({grab});
  return b;
}

std::string fault_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const ExecutionFault& e) {
    CHECK(e.kind() == ExecutionFault::Kind::Backend);
    return e.what();
  }
  FAIL("no fault");
  return "";
}

/// CPU time of the calling thread: what a request cost the server, however
/// long a loaded machine kept the thread from a core.
double thread_cpu_seconds() {
  timespec t{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + t.tv_nsec / 1e9;
}

int count(const std::vector<std::string>& v, const std::string& x) {
  return static_cast<int>(std::count(v.begin(), v.end(), x));
}

/// A backend that stands still; counts its halts (from the server's thread).
class StillBackend : public Backend {
 public:
  explicit StillBackend(std::atomic<int>& halts) : halts_(halts) {}
  void bind_actions(const std::vector<ActionSpec>&) override {}
  void reset(std::uint64_t) override { t_ = 0.0; }
  PoseFrame observe(const std::vector<std::string>& entities) const override {
    PoseFrame f;
    f.entities = entities;
    f.poses.resize(entities.size());
    return f;
  }
  Status start(int) override { return Status::Running; }
  Status update(int) override { return Status::Running; }
  void halt(int) override { ++halts_; }
  void step(double dt) override { t_ += dt; }
  double time() const override { return t_; }

 private:
  std::atomic<int>& halts_;
  double t_ = 0.0;
};

/// RobotServer serving StillBackends on `address` in a thread.
struct ServerThread {
  ServerThread(const std::string& address, int watchdog_ms = 1000, int owner_timeout_ms = 60000)
      : server([this](const YAML::Node&, const std::vector<ActionSpec>&,
                      const SourceLocation&) { return std::make_shared<StillBackend>(halts); },
               options(address, watchdog_ms, owner_timeout_ms)) {
    endpoint = server.bind();
    thread = std::thread([this] { server.serve(stop); });
  }
  ~ServerThread() {
    stop = true;
    thread.join();
  }
  static net::RobotServerOptions options(const std::string& address, int watchdog_ms,
                                         int owner_timeout_ms) {
    net::RobotServerOptions o;
    o.bind = address;
    o.watchdog_ms = watchdog_ms;
    o.owner_timeout_ms = owner_timeout_ms;
    return o;
  }
  std::atomic<int> halts{0};
  std::atomic<bool> stop{false};
  net::RobotServer server;
  std::string endpoint;
  std::thread thread;
};

/// A raw REQ client of the server.
struct RawClient {
  explicit RawClient(const std::string& address) : socket(ZMQ_REQ) { socket.connect(address); }
  json ask(const std::string& op, json fields = json::object()) {
    fields["ilbert_robot"] = 1;
    fields["id"] = next_id++;
    fields["op"] = op;
    return ask_text(fields.dump());
  }
  json ask_text(const std::string& text) {
    std::string reply;
    REQUIRE(socket.send(text, 30000));  // a hang's bound, not a deadline of the protocol
    REQUIRE(socket.receive(reply, 30000));
    return json::parse(reply);
  }
  json hello() {
    return ask("hello", {{"task", "t"},
                         {"entities", json::array()},
                         {"actions",
                          {{{"name", "grab"}, {"primitive", "grasp"}, {"params", json::object()}}}},
                         {"robot", json::object()}});
  }
  net::Socket socket;
  long next_id = 1;
};

}  // namespace

TEST_CASE("a deeply nested reply is a backend fault with a halt, not a crash",
          "[net_backend][protocol]") {
  test::TempDir dir("proto_deep");
  ScriptedRobot peer(ipc(dir, "robot"), robot());
  auto b = client(ipc(dir, "robot"));
  b->reset(1);
  REQUIRE(b->start(0) == Status::Running);
  // 100,000 levels: a stack overflow in any recursive reader or writer.
  peer.reply_text_next("observe", R"({"ilbert_robot": 1, "id": 4, "time": 0, "poses": )" +
                                      std::string(100000, '[') + std::string(100000, ']') +
                                      R"(, "stamps": []})");
  const std::string what = fault_of([&] { b->observe({"cube"}); });
  CHECK(what.find("nests deeper than 64 levels") != std::string::npos);
  CHECK(what.find("grab halted") != std::string::npos);
  CHECK(peer.ops().back() == "halt");
}

TEST_CASE("the nesting depth of message text is counted without parsing it", "[protocol]") {
  CHECK(net::json_depth(R"({"a": [1, {"b": []}]})") == 4);
  CHECK(net::json_depth(R"({"a": "[[[[{{{{\"[[["})") == 1);     // brackets in strings do not nest
  CHECK(net::json_depth(std::string(1000000, '['), 64) == 65);  // stops counting past the limit
  CHECK_THROWS_AS(net::parse_json("{\"a\":" + std::string(65, '[') + std::string(65, ']') + "}"),
                  net::ProtocolError);
  CHECK_NOTHROW(net::parse_json("{\"a\":" + std::string(63, '[') + std::string(63, ']') + "}"));
}

TEST_CASE("an error reply to halt is 'halt failed', not 'halted'", "[net_backend][protocol]") {
  test::TempDir dir("proto_halt");
  ScriptedRobot peer(ipc(dir, "robot"), robot("running", "brake not engaged"));
  auto b = client(ipc(dir, "robot"));
  b->reset(1);
  REQUIRE(b->start(0) == Status::Running);
  const std::string what = fault_of([&] { b->halt(0); });
  CHECK(what.find("halt of grab failed: brake not engaged") != std::string::npos);

  // The halt sent after another fault: its error reply is reported too.
  auto b2 = client(ipc(dir, "robot"));
  b2->reset(1);
  REQUIRE(b2->start(0) == Status::Running);
  peer.reply_text_next("observe", "garbage");
  const std::string after = fault_of([&] { b2->observe({"cube"}); });
  CHECK(after.find("garbage") != std::string::npos);
  CHECK(after.find("halt of grab failed: brake not engaged") != std::string::npos);
  CHECK(after.find("grab halted") == std::string::npos);
}

TEST_CASE("'idle' for a running action is a backend fault with a halt", "[net_backend][protocol]") {
  test::TempDir dir("proto_idle");
  ScriptedRobot peer(ipc(dir, "robot"), robot("idle"));
  auto b = client(ipc(dir, "robot"));
  b->reset(1);
  REQUIRE(b->start(0) == Status::Running);
  const std::string what = fault_of([&] { b->update(0); });
  CHECK(what.find("idle") != std::string::npos);
  CHECK(what.find("grab halted") != std::string::npos);
  CHECK(count(peer.ops(), "halt") == 1);
}

TEST_CASE("a malformed net_backend address is refused when configured, before connecting",
          "[net_backend][protocol]") {
  for (const std::string bad :
       {std::string("tcp://127.0.0.1:99999"), std::string("tcp://127.0.0.1:0"),
        std::string("tcp://robot"), std::string("tcp://:5555"), std::string("tcp://*:5555"),
        std::string("tcp://robot:55a5"), std::string("udp://robot:5555"), std::string("robot:5555"),
        std::string("ipc://"), "ipc:///" + std::string(120, 'a'), std::string("inproc://robot")}) {
    INFO(bad);
    try {
      client(bad);
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK(e.where().file == "p.yaml");
      CHECK(e.message().find("net_backend address") != std::string::npos);
    }
  }
  CHECK(net::address_problem("tcp://127.0.0.1:*", true).empty());
  CHECK(net::address_problem("tcp://robot.local:5555", false).empty());
  CHECK(net::address_problem("ipc:///run/robot.sock", false).empty());
  CHECK_FALSE(net::address_problem("tcp://127.0.0.1:65536", true).empty());
}

TEST_CASE("serve-backend refuses a request over its size bound before parsing it",
          "[serve_backend][protocol]") {
  net::RobotServer server([](const YAML::Node&, const std::vector<ActionSpec>&,
                             const SourceLocation&) { return std::shared_ptr<Backend>(); },
                          net::RobotServerOptions{});
  // 20 MB of brackets: parsed, it would take seconds and nest 20 million deep.
  const std::string huge = std::string(10'000'000, '[') + std::string(10'000'000, ']');
  const double cpu0 = thread_cpu_seconds();
  const json reply = json::parse(server.handle(huge));
  CHECK(thread_cpu_seconds() - cpu0 < 0.2);
  CHECK(reply["error"].get<std::string>().find("at most 1048576 bytes") != std::string::npos);
  // Just under the bound, too deep: refused by the depth, not parsed either.
  const json deep = json::parse(server.handle(std::string(500'000, '[')));
  CHECK(deep["error"].get<std::string>().find("nests deeper than 64") != std::string::npos);
}

TEST_CASE("an error reply to a request that breaks the schema carries its id",
          "[serve_backend][protocol]") {
  net::RobotServer server([](const YAML::Node&, const std::vector<ActionSpec>&,
                             const SourceLocation&) { return std::shared_ptr<Backend>(); },
                          net::RobotServerOptions{});
  const json r1 = json::parse(server.handle(R"({"ilbert_robot": 1, "id": 7, "op": "jump"})"));
  CHECK(r1["id"] == 7);
  CHECK(r1.contains("error"));
  const json r2 = json::parse(server.handle(R"({"ilbert_robot": 1, "id": 8, "op": "step"})"));
  CHECK(r2["id"] == 8);
  CHECK(r2["error"].get<std::string>().find("request_step") != std::string::npos);
  const json r3 = json::parse(server.handle(R"({"ilbert_robot": 1, "id": -3, "op": "bye"})"));
  CHECK(r3["id"] == 0);  // not an id: the schema's smallest
}

TEST_CASE("a robot session has one owner; other clients are refused until its bye",
          "[serve_backend][protocol]") {
  test::TempDir dir("proto_owner");
  ServerThread robot_side(ipc(dir, "robot"));
  RawClient owner(robot_side.endpoint), other(robot_side.endpoint);
  REQUIRE_FALSE(owner.hello().contains("error"));
  REQUIRE(owner.ask("start", {{"action", "grab"}})["status"] == "running");
  for (const auto& [op, fields] :
       std::vector<std::pair<std::string, json>>{{"hello", json()},
                                                 {"halt", {{"action", "grab"}}},
                                                 {"start", {{"action", "grab"}}},
                                                 {"step", {{"dt", 0.1}}},
                                                 {"bye", json::object()}}) {
    INFO(op);
    const json r = op == "hello" ? other.hello() : other.ask(op, fields);
    CHECK(r["error"].get<std::string>().find("busy: another client owns this robot session") !=
          std::string::npos);
  }
  CHECK(robot_side.halts == 0);  // the other client's halt did nothing
  CHECK(owner.ask("status", {{"action", "grab"}})["status"] == "running");
  // The owner's own step is bounded: a dt of 1e308 s (or negative) jumps no clock.
  for (const double dt : {1e308, 10.5, -1.0}) {
    INFO(dt);
    const json r = owner.ask("step", {{"dt", dt}});
    REQUIRE(r.contains("error"));
    CHECK(r["error"].get<std::string>().find("request_step") != std::string::npos);
  }
  CHECK_FALSE(owner.ask("step", {{"dt", 10.0}}).contains("error"));
  REQUIRE_FALSE(owner.ask("bye").contains("error"));
  CHECK(robot_side.halts == 1);  // the bye halted the running action
  // Free again: a non-hello is still refused, a hello takes the session.
  CHECK(other.ask("start", {{"action", "grab"}}).contains("error"));
  CHECK_FALSE(other.hello().contains("error"));
  CHECK(other.ask("start", {{"action", "grab"}})["status"] == "running");
  CHECK(owner.ask("status", {{"action", "grab"}})["error"].get<std::string>().find("busy") !=
        std::string::npos);
}

TEST_CASE("an owner silent past the owner timeout loses the session to a new hello",
          "[serve_backend][protocol]") {
  test::TempDir dir("proto_owner_timeout");
  // 2 s: the refusal right after the owner's hello must come within it, and
  // a loaded machine may hold this thread between two requests for a while.
  ServerThread robot_side(ipc(dir, "robot"), 1000, 2000);
  RawClient owner(robot_side.endpoint), other(robot_side.endpoint);
  REQUIRE_FALSE(owner.hello().contains("error"));
  CHECK(other.hello()["error"].get<std::string>().find("busy") != std::string::npos);
  // At least the timeout since the owner's last request (its hello).
  std::this_thread::sleep_for(std::chrono::milliseconds(2100));
  // Not the owner's session: only a hello takes it.
  CHECK(other.ask("step", {{"dt", 0.1}})["error"].get<std::string>().find("say hello first") !=
        std::string::npos);
  CHECK_FALSE(other.hello().contains("error"));
  CHECK(owner.ask("step", {{"dt", 0.1}})["error"].get<std::string>().find("busy") !=
        std::string::npos);
}

TEST_CASE("large messages of another client do not starve the owner's watchdog",
          "[serve_backend][protocol]") {
  test::TempDir dir("proto_watchdog");
  ServerThread robot_side(ipc(dir, "robot"), 300);
  RawClient owner(robot_side.endpoint), flood(robot_side.endpoint);
  REQUIRE_FALSE(owner.hello().contains("error"));
  REQUIRE(owner.ask("start", {{"action", "grab"}})["status"] == "running");
  const auto t0 = std::chrono::steady_clock::now();
  // The owner falls silent; another client keeps sending 8 MB requests.
  const std::string big = R"({"ilbert_robot": 1, "id": 1, "op": "hello", "robot": {"x": [)" +
                          std::string(8'000'000, '1') + "]}}";
  // Until the watchdog fires; 30 s only bounds a server that never lets it
  // (without the check after each request the flood keeps it from firing at
  // all). How soon it fires is the scheduler's on a loaded machine.
  double fired_after = -1.0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
    const json r = flood.ask_text(big);
    CHECK(r["error"].get<std::string>().find("at most") != std::string::npos);
    if (robot_side.halts > 0) {
      fired_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      break;
    }
  }
  INFO("watchdog fired after " << fired_after << " s");
  CHECK(fired_after > 0.0);
}

TEST_CASE("a bad --bind is bad input, a port in use the environment; never an internal error",
          "[serve_backend][cli]") {
  const std::string pipeline = (test::source_dir() / "pipelines/trash_disposal.yaml").string();
  for (const char* bad :
       {"tcp://127.0.0.1:99999", "tcp://127.0.0.1", "udp://127.0.0.1:5555", "127.0.0.1:5555",
        "tcp://10.254.254.254:5555", "inproc://robot", "ipc:///no/such/folder/robot.sock"}) {
    INFO(bad);
    // `timeout`: a server that did bind would serve on (generous: it only
    // bounds that hang, a loaded machine may start the command slowly).
    const auto r = test::run_cli("serve-backend " + pipeline + " --bind " + bad, "timeout 120");
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("internal error") == std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);  // one line
  }
  net::Socket taken(ZMQ_REP);
  const std::string endpoint = taken.bind("tcp://127.0.0.1:*");
  const auto r = test::run_cli("serve-backend " + pipeline + " --bind " + endpoint);
  INFO(r.err);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("in use") != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}

TEST_CASE("validate refuses a malformed net_backend address at its stage", "[net_backend][cli]") {
  test::TempDir dir("proto_validate");
  test::write_text(dir / "p.yaml", R"(ilbert: 1
task: reach
entities:
  objects: [cube]
  hand: [hand.wrist]
features:
  - {name: dis_hand_cube, kind: distance, of: [hand.wrist, cube]}
actions:
  - {name: reach_cube, primitive: move_to}
stages:
  segmenter: {plugin: ground_truth_labels}
  backend:
    plugin: net_backend
    params: {address: "tcp://127.0.0.1:99999"}
)");
  const auto r = test::run_cli("validate " + (dir / "p.yaml").string());
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("p.yaml:") != std::string::npos);
  CHECK(r.err.find("not a number from 1 to 65535") != std::string::npos);
}

TEST_CASE("the summary of a backend fault names the fault, not the tree's verdict",
          "[net_backend][cli]") {
  test::TempDir dir("proto_summary");
  const auto src = test::source_dir() / "pipelines";
  for (const char* sub : {"worlds", "models"})
    if (std::filesystem::exists(src / sub))
      std::filesystem::copy(src / sub, dir / sub, std::filesystem::copy_options::recursive);
  std::string text;
  {
    std::ifstream in(src / "trash_disposal.yaml");
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  text = text.substr(0, text.find("\nscenarios:") + 1);  // their overrides are sim_tabletop's
  const std::string sim = "backend: {plugin: sim_tabletop, params: {}}";
  REQUIRE(text.find(sim) != std::string::npos);
  text.replace(text.find(sim), sim.size(),
               "backend: {plugin: net_backend, params: {address: \"" + ipc(dir, "nobody") +
                   "\", hello_timeout_ms: 200}}");
  test::write_text(dir / "p.yaml", text);
  const auto r = test::run_cli("run " + (dir / "p.yaml").string() + " --no-teacher --out " +
                               (dir / "out").string());
  INFO(r.out << r.err);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("task NOT done: stopped by a backend fault") != std::string::npos);
  CHECK(r.out.find("no reply to 'hello'") != std::string::npos);
  CHECK(r.out.find("check failed") == std::string::npos);
}

TEST_CASE("a pose outside the world's workspace is a backend fault with a halt",
          "[net_backend][protocol]") {
  test::TempDir dir("proto_workspace");
  Pipeline p;
  p.world = test::source_dir() / "pipelines/worlds/tabletop_trash.yaml";
  const World world = World::load(p.world);
  CHECK(world.workspace.sizes().maxCoeff() < 5.0);  // the table's surroundings, not 25 m
  ScriptedRobot::Answer far = [](const json& req) -> json {
    if (req["op"] == "observe")
      return {{"time", 0.0}, {"poses", {{25.0, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0}}}, {"stamps", {0.0}}};
    return robot()(req);
  };
  ScriptedRobot peer(ipc(dir, "robot"), far);
  YAML::Node params;
  params["address"] = ipc(dir, "robot");
  generous_deadlines(params);
  params["max_pose_age_s"] = 0.5;
  params["robot"] = YAML::Node(YAML::NodeType::Map);
  net::NetBackend b;
  PluginContext ctx;
  ctx.pipeline = &p;
  b.configure(params, ctx);
  ActionSpec grab;
  grab.name = "grab";
  grab.primitive = "grasp";
  b.bind_actions({grab});
  b.reset(1);
  REQUIRE(b.start(0) == Status::Running);
  const std::string what = fault_of([&] { b.observe({"trash"}); });
  CHECK(what.find("pose of trash at (25, 0.2, 0.3) is outside the world's workspace") !=
        std::string::npos);
  CHECK(what.find("grab halted") != std::string::npos);
}

TEST_CASE("mutated messages are answered or refused, never a crash", "[protocol][fuzz]") {
  std::atomic<int> halts{0};
  net::RobotServer server(
      [&](const YAML::Node&, const std::vector<ActionSpec>&, const SourceLocation&) {
        return std::make_shared<StillBackend>(halts);
      },
      net::RobotServerOptions{});
  const std::vector<std::string> valid = {
      R"({"ilbert_robot": 1, "id": 1, "op": "hello", "task": "t", "entities": ["cube"], "actions": [{"name": "grab", "primitive": "grasp", "params": {"gap": [0.1, 0.2]}}], "robot": {"noise": 0.01}})",
      R"({"ilbert_robot": 1, "id": 2, "op": "observe", "entities": ["cube"]})",
      R"({"ilbert_robot": 1, "id": 3, "op": "start", "action": "grab"})",
      R"({"ilbert_robot": 1, "id": 4, "op": "step", "dt": 0.033})"};
  const std::string junk = "[]{}\",:\\0e-+.9 \x01\xff";
  std::mt19937 rng(7);
  for (int i = 0; i < 3000; ++i) {
    std::string text = valid[rng() % valid.size()];
    for (int m = 1 + static_cast<int>(rng() % 4); m > 0; --m) {
      const size_t at = rng() % (text.size() + 1);
      switch (rng() % 4) {
        case 0:
          text.insert(at, std::string(1 + rng() % 200, junk[rng() % junk.size()]));
          break;
        case 1:
          if (at < text.size()) text.erase(at, 1 + rng() % 8);
          break;
        case 2:
          if (at < text.size()) text[at] = junk[rng() % junk.size()];
          break;
        default:
          text = text.substr(0, at);
      }
    }
    INFO(text);
    const json reply = json::parse(server.handle(text));  // the server always answers JSON
    CHECK(reply["ilbert_robot"] == 1);
    CHECK(reply.contains("id"));
    try {                     // the client side: accepted or a ProtocolError, nothing else
      net::parse_json(text);  // first: the nesting bound
      net::check_text(text, {"request"});
    } catch (const net::ProtocolError&) {
    }
  }
}
