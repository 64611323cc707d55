// net_backend across two processes (docs/robot-protocol.md): the trash
// pipeline and its refinement scenarios run with the simulator behind
// `ilbert serve-backend` exactly as in process, and every fault (a robot side
// killed or stalled mid-action, garbage, NaN or stale poses, an action that
// never ends) ends in a halt and a clear report, never a hang. Kill and stall
// moments are protocol events (the tick that first runs an action), not
// wall-clock sleeps.
#include <signal.h>
#include <zmq.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <functional>
#include <thread>

#include "ilbert/refinement.hpp"
#include "ilbert/robot_protocol.hpp"
#include "support/robot_process.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"

using namespace ilbert;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

fs::path trash_pipeline() { return test::source_dir() / "pipelines/trash_disposal.yaml"; }

std::string ipc(const test::TempDir& dir, const std::string& name) {
  return "ipc://" + (dir / name).string();
}

/// The trash pipeline over the network (over_network's generous deadlines
/// unless `deadlines` sets others).
struct NetSession {
  NetSession(test::TrashSession& local, const std::string& address,
             const YAML::Node& deadlines = YAML::Node(YAML::NodeType::Map))
      : session(test::over_network(local.session.pipeline(), address, deadlines), *local.registry,
                local.quiet) {}
  Session session;
};

int action_index(const LearnedModel& m, const std::string& name) {
  for (size_t i = 0; i < m.model.actions.size(); ++i)
    if (m.model.actions[i].name == name) return static_cast<int>(i);
  return -1;
}

/// Calls `fire` once, after the first tick that leaves `action` running.
std::function<void(const TickReport&, const std::vector<double>&)> when_running(
    int action, std::function<void()> fire) {
  auto fired = std::make_shared<bool>(false);
  return [=](const TickReport& r, const std::vector<double>&) {
    if (!*fired && r.running_action == action) {
      *fired = true;
      fire();
    }
  };
}

/// A proxy between client and robot side that passes every message through
/// and lets `corrupt` rewrite a reply (given the request it answers).
class Proxy {
 public:
  using Corrupt = std::function<std::string(const json& request, const std::string& reply)>;
  Proxy(const std::string& front, const std::string& back, Corrupt corrupt)
      : front_(ZMQ_REP), back_(ZMQ_REQ), corrupt_(std::move(corrupt)) {
    front_.bind(front);
    back_.connect(back);
    thread_ = std::thread([this] { loop(); });
  }
  ~Proxy() {
    stop_ = true;
    thread_.join();
  }

 private:
  void loop() {
    while (!stop_) {
      std::string req, rep;
      if (!front_.receive(req, 50)) continue;
      if (!back_.send(req, 30000) || !back_.receive(rep, 30000)) return;
      front_.send(corrupt_(json::parse(req), rep), 30000);
    }
  }
  net::Socket front_, back_;
  Corrupt corrupt_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// Corrupts the first observe reply after `action` started with `how`.
Proxy::Corrupt after_start(const std::string& action, std::function<std::string(json reply)> how) {
  auto armed = std::make_shared<int>(0);  // 0 waiting, 1 armed, 2 done
  return [=](const json& req, const std::string& reply) {
    if (*armed == 0 && req["op"] == "start" && req["action"] == action) *armed = 1;
    if (*armed == 1 && req["op"] == "observe") {
      *armed = 2;
      return how(json::parse(reply));
    }
    return reply;
  };
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST_CASE("the trash task runs the same with the simulator in another process", "[net]") {
  test::TrashSession local;
  test::TempDir dir("net_same");
  const LearnedModel model = local.learn(dir / "recordings", 1);
  test::RobotProcess robot(trash_pipeline(), ipc(dir, "robot"));
  NetSession net(local, robot.endpoint());
  for (std::uint64_t seed : {1, 2}) {
    ExecuteOptions eo;
    eo.seed = seed;
    const ExecutionReport here = local.session.execute(model, eo);
    const ExecutionReport there = net.session.execute(model, eo);
    INFO("seed " << seed << ": here " << here.failure << ", there " << there.failure);
    if (seed == 1) CHECK(there.success);  // the demonstrations' seed: measured a success
    CHECK(there.success == here.success);
    CHECK(there.check == here.check);
    CHECK(there.fault.empty());
    CHECK(there.actions_started == here.actions_started);
    CHECK(there.ticks == here.ticks);
    CHECK(there.final_features == here.final_features);  // bit-identical poses over JSON
  }
}

TEST_CASE("refinement scenarios resolve over the network as in process", "[net]") {
  test::TrashSession local;
  test::TempDir dir("net_refine");
  save_model(local.learn(dir / "recordings", 4), dir / "learned");
  test::RobotProcess robot(trash_pipeline(), ipc(dir, "robot"));
  NetSession net(local, robot.endpoint());
  int asked = 0;
  for (const auto& spec : local.session.pipeline().scenarios) {  // every refinement scenario
    const std::string& scenario = spec.name;
    auto refine = [&](Session& s, const std::string& copy) {
      fs::copy(dir / "learned", dir / copy, fs::copy_options::recursive);
      ModelStore store = ModelStore::open(dir / copy, s.pipeline());
      auto teacher = s.make_teacher("", scenario);
      Refiner refiner(s, store, *teacher);
      ExecuteOptions eo;
      eo.scenario = scenario;
      eo.seed = 5;
      return refiner.execute(eo);
    };
    const RefinementReport here = refine(local.session, scenario + "_here");
    const RefinementReport there = refine(net.session, scenario + "_there");
    INFO(scenario << ": " << there.execution.failure);
    CHECK(there.execution.success);
    asked += there.questions > 0;  // the scenario needed the teacher over the network too
    CHECK(there.questions == here.questions);
    CHECK(there.records.size() == here.records.size());
    CHECK(there.execution.actions_started == here.execution.actions_started);
  }
  CHECK(asked >= 4);
}

TEST_CASE("a robot side killed or stalled mid-action halts the run within the deadline",
          "[net][fault]") {
  test::TrashSession local;
  test::TempDir dir("net_kill");
  const LearnedModel model = local.learn(dir / "recordings", 1);
  const int carry = action_index(model, "move_to_trashcan");
  REQUIRE(carry >= 0);
  for (const int sig : {SIGKILL, SIGSTOP}) {
    test::RobotProcess robot(trash_pipeline(), ipc(dir, "robot" + std::to_string(sig)));
    // The request deadline is the fault's: 2 s, not shorter, so that a reply
    // of the live robot side before the signal is never taken for one on a
    // loaded machine. The halt goes to a dead or stopped robot side.
    YAML::Node deadlines;
    deadlines["request_timeout_ms"] = 2000;
    deadlines["halt_timeout_ms"] = 300;
    NetSession net(local, robot.endpoint(), deadlines);
    ExecuteOptions eo;
    eo.on_tick = when_running(carry, [&] { robot.signal(sig); });
    const auto t0 = std::chrono::steady_clock::now();
    const ExecutionReport r = net.session.execute(model, eo);
    INFO(r.failure);
    CHECK(seconds_since(t0) < 60.0);  // a hang's bound: the run ends, it does not wait on
    CHECK_FALSE(r.success);
    CHECK(r.fault == "backend");
    CHECK(r.failure.find("no reply") != std::string::npos);
    CHECK(r.failure.find("move_to_trashcan") != std::string::npos);  // the halt it tried
    REQUIRE_FALSE(r.actions_started.empty());
    CHECK(r.actions_started.back() == "move_to_trashcan");
  }
}

TEST_CASE("garbage, NaN and stale poses from the robot side stop the run with the reason",
          "[net][fault]") {
  test::TrashSession local;
  test::TempDir dir("net_garbage");
  const LearnedModel model = local.learn(dir / "recordings", 1);
  test::RobotProcess robot(trash_pipeline(), ipc(dir, "robot"));
  struct Case {
    const char* what;
    const char* expect;
    std::function<std::string(json)> how;
  };
  const std::vector<Case> cases = {
      {"garbage", "garbage", [](json) { return std::string("\x01\x02not json"); }},
      {"NaN", "breaks the protocol schema",
       [](json r) {
         r["poses"][0][1] = nullptr;  // what a JSON encoder writes for NaN
         return r.dump();
       }},
      {"stale", "stale pose of",
       [](json r) {
         r["stamps"][1] = r["time"].get<double>() - 3.0;
         return r.dump();
       }},
      {"wrong id", "where", [](json r) {
         r["id"] = r["id"].get<long>() + 7;
         return r.dump();
       }}};
  int n = 0;
  for (const auto& c : cases) {
    const std::string front = ipc(dir, "proxy" + std::to_string(n++));
    Proxy proxy(front, robot.endpoint(), after_start("move_to_trash", c.how));
    NetSession net(local, front);
    const ExecutionReport r = net.session.execute(model, ExecuteOptions{});
    INFO(c.what << ": " << r.failure);
    CHECK_FALSE(r.success);
    CHECK(r.fault == "backend");
    CHECK(r.failure.find(c.expect) != std::string::npos);
    CHECK(r.failure.find("move_to_trash halted") != std::string::npos);
  }
}

TEST_CASE("no robot side: the first request times out with the address named", "[net][fault]") {
  test::TrashSession local;
  test::TempDir dir("net_none");
  const LearnedModel model = local.learn(dir / "recordings", 1);
  YAML::Node d;
  d["hello_timeout_ms"] = 200;
  Session net(test::over_network(local.session.pipeline(), ipc(dir, "nobody"), d), *local.registry,
              local.quiet);
  const ExecutionReport r = net.execute(model, ExecuteOptions{});
  CHECK(r.fault == "backend");
  CHECK(r.failure.find("nobody") != std::string::npos);
  CHECK(r.failure.find("no reply to 'hello'") != std::string::npos);
}

TEST_CASE("the robot side rejects bad robot params at the client's place", "[net]") {
  test::TrashSession local;
  test::TempDir dir("net_badparams");
  const LearnedModel model = local.learn(dir / "recordings", 1);
  test::RobotProcess robot(trash_pipeline(), ipc(dir, "robot"));
  YAML::Node extra;
  extra["robot"]["no_such_param"] = 1;
  Session net(test::over_network(local.session.pipeline(), robot.endpoint(), extra),
              *local.registry, local.quiet);
  try {
    net.execute(model, ExecuteOptions{});
    FAIL("bad robot params were accepted");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("no_such_param") != std::string::npos);
    CHECK(std::string(e.what()).find("robot side") != std::string::npos);
  }
}

TEST_CASE("an action past its YAML timeout is halted and reported", "[net][fault]") {
  test::TrashSession local;
  test::TempDir dir("net_timeout");
  const LearnedModel model = local.learn(dir / "recordings", 1);
  Pipeline p = local.session.pipeline();
  p.actions[p.action_index("move_to_trashcan")].timeout = 0.2;  // it needs about a second
  test::RobotProcess robot(trash_pipeline(), ipc(dir, "robot"));
  for (const bool remote : {false, true}) {
    Session s(remote ? test::over_network(p, robot.endpoint()) : p, *local.registry, local.quiet);
    const ExecutionReport r = s.execute(model, ExecuteOptions{});
    INFO((remote ? "net: " : "local: ") << r.failure);
    CHECK_FALSE(r.success);
    CHECK(r.fault == "timeout");
    CHECK(r.failure.find("move_to_trashcan did not end within its timeout of 0.2 s") !=
          std::string::npos);
    REQUIRE_FALSE(r.halted.empty());
    CHECK(r.halted.back() == "move_to_trashcan");
  }
}

TEST_CASE("a run's length is robot time since its start, not the robot's clock", "[net]") {
  test::TrashSession local;
  test::TempDir dir("net_clock");
  const LearnedModel model = local.learn(dir / "recordings", 1);
  test::RobotProcess robot(trash_pipeline(), ipc(dir, "robot"));
  // A robot whose clock reads 100000 s at the start of the episode.
  Proxy proxy(ipc(dir, "proxy"), robot.endpoint(), [](const json&, const std::string& reply) {
    json r = json::parse(reply);
    if (r.contains("time")) r["time"] = r["time"].get<double>() + 100000.0;
    if (r.contains("stamps"))
      for (auto& s : r["stamps"]) s = s.get<double>() + 100000.0;
    return r.dump();
  });
  NetSession net(local, ipc(dir, "proxy"));
  const ExecutionReport here = local.session.execute(model, ExecuteOptions{});
  const ExecutionReport there = net.session.execute(model, ExecuteOptions{});
  INFO(there.failure);
  CHECK(there.success == here.success);
  CHECK(there.seconds == Approx(here.seconds).margin(1e-6));
  CHECK(there.seconds < 1000.0);
}

TEST_CASE("without a teacher an action that keeps failing stops at its default timeout",
          "[net][fault]") {
  test::TrashSession local;
  test::TempDir dir("net_default_timeout");
  const LearnedModel model = local.learn(dir / "recordings", 1);
  const int first = action_index(model, "move_to_trash");
  REQUIRE(first >= 0);
  const double demonstrated = model.model.actions[first].demonstrated_s;
  CHECK(demonstrated > 0.5);         // learned from the demonstrations' segments
  CHECK(3.0 * demonstrated < 10.0);  // so the default is the 10 s floor
  // The robot's move_to_trash crawls and gives up after 0.5 s, every time:
  // the tree restarts it (its pre-condition holds, its post-condition not).
  Pipeline p = local.session.pipeline();
  StageSpec& backend = p.stages.at("backend");
  backend.params.reset(YAML::Clone(backend.params));  // not the session's own node
  YAML::Node slow;
  slow["speed"] = 0.001;
  slow["timeout_s"] = 0.5;
  backend.params["action_overrides"]["move_to_trash"] = slow;
  test::RobotProcess robot(trash_pipeline(), ipc(dir, "robot"));
  for (const bool remote : {false, true}) {
    Session s(remote ? test::over_network(p, robot.endpoint()) : p, *local.registry, local.quiet);
    const ExecutionReport r = s.execute(model, ExecuteOptions{});
    INFO((remote ? "net: " : "local: ") << r.failure);
    CHECK(r.fault == "timeout");
    CHECK(r.failure.find("action move_to_trash ran") != std::string::npos);
    CHECK(r.failure.find("default timeout is 10 s") != std::string::npos);
    CHECK(r.ticks < p.execution.max_ticks / 2);  // not restarted until max_ticks
    REQUIRE_FALSE(r.halted.empty());
    CHECK(r.halted.back() == "move_to_trash");
  }
}
