// The robot protocol's cost (`make bench`): the same tick as
// BM_SimTabletopTicks (observe, update the running action, step 1/30 s), with
// the simulator behind net_backend in another process (`ilbert serve-backend`)
// over loopback TCP and over a Unix socket. A tick is three round trips;
// target: well under one 30 Hz period (33 ms) added per tick.
// BM_BareZmqRoundTrips is the floor: the same three requests and replies
// (texts recorded from serve-backend), the same REQ and ROUTER sockets, and
// nothing read or written on either side; BM_NetBackendToBareRatio
// alternates a tick and the three bare round trips so load hits both alike.
#include <benchmark/benchmark.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <zmq.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "ilbert/pipeline.hpp"
#include "net_backend/client.hpp"
#include "support/robot_process.hpp"

using namespace ilbert;

namespace {

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

std::string socket_file(const char* what) {
  return (std::filesystem::temp_directory_path() /
          ("ilbert-bench-" + std::to_string(getpid()) + "-" + what + ".sock"))
      .string();
}

const std::filesystem::path& trash_file() {
  static const std::filesystem::path f =
      std::filesystem::path(ILBERT_SOURCE_DIR) / "pipelines/trash_disposal.yaml";
  return f;
}

/// net_backend against serve-backend, the trash task's actions bound, and
/// one tick of the simulator's loop.
struct NetRig {
  explicit NetRig(bool tcp)
      : pipeline(load_pipeline(trash_file(), nullptr)),
        robot(trash_file(), tcp ? "tcp://127.0.0.1:*" : "ipc://" + socket_file("robot")) {
    YAML::Node params = YAML::Load(
        "{request_timeout_ms: 5000, hello_timeout_ms: 10000, halt_timeout_ms: 300, "
        "max_pose_age_s: 0.5, robot: {}}");
    params["address"] = robot.endpoint();
    PluginContext ctx;
    ctx.pipeline = &pipeline;
    ctx.role = "backend";
    backend.configure(params, ctx);
    backend.bind_actions(pipeline.actions);
    entities = pipeline.entity_names();
    task = {pipeline.action_index("move_to_trash"), pipeline.action_index("grasp_trash"),
            pipeline.action_index("move_to_trashcan"), pipeline.action_index("release_trash")};
    backend.reset(seed);
    status = backend.start(task[step]);
  }
  void tick() {
    const PoseFrame frame = backend.observe(entities);
    benchmark::DoNotOptimize(frame.poses.data());
    if (status == Status::Running) status = backend.update(task[step]);
    if (status != Status::Running) {
      if (++step == task.size()) {
        step = 0;
        backend.reset(++seed);
      }
      status = backend.start(task[step]);
    }
    backend.step(1.0 / 30.0);
  }

  Pipeline pipeline;
  test::RobotProcess robot;
  net::NetBackend backend;
  std::vector<std::string> entities;
  std::vector<int> task;
  std::uint64_t seed = 0;
  std::size_t step = 0;
  Status status = Status::Idle;
};

void BM_NetBackendTicks(benchmark::State& state) {
  const bool tcp = state.range(0) == 0;
  NetRig rig(tcp);
  const auto t0 = std::chrono::steady_clock::now();
  const double p0 = process_cpu_seconds();
  for (auto _ : state) rig.tick();
  const double ticks = static_cast<double>(state.iterations());
  state.counters["ticks/s"] = benchmark::Counter(ticks, benchmark::Counter::kIsRate);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The fraction of one 30 Hz period a tick takes (the budget it must stay well under).
  state.counters["of_30Hz"] = seconds / ticks * 30.0;
  // The CPU column is this thread's (the client's own work); this is the
  // whole client process's, ZeroMQ's I/O thread included.
  state.counters["proc_cpu_us"] = (process_cpu_seconds() - p0) / ticks * 1e6;
  state.SetLabel(tcp ? "tcp loopback" : "ipc");
}
BENCHMARK(BM_NetBackendTicks)->Arg(0)->Arg(1)->UseRealTime()->Unit(benchmark::kMicrosecond);

/// The three requests of a tick (observe, status of a running action, step)
/// as net_backend writes them, and serve-backend's replies to them, recorded
/// once over a plain REQ socket.
struct TickTexts {
  std::array<std::string, 3> requests, replies;
};

TickTexts record_tick(const Pipeline& pipeline, const std::string& endpoint) {
  using json = nlohmann::json;
  net::Socket socket(ZMQ_REQ);
  socket.connect(endpoint);
  long id = 1;
  const auto ask = [&](const std::string& text) {
    std::string reply;
    if (!socket.send(text, 5000) || !socket.receive(reply, 5000))
      throw std::runtime_error("serve-backend did not answer " + text.substr(0, 60));
    if (reply.find("\"error\"") != std::string::npos)
      throw std::runtime_error("serve-backend refused " + text.substr(0, 60) + ": " + reply);
    return reply;
  };
  const auto request = [&](const char* op, const std::string& fields) {
    std::string text =
        "{\"ilbert_robot\":1,\"id\":" + std::to_string(id++) + ",\"op\":\"" + op + "\"";
    if (!fields.empty()) text += "," + fields;
    return text + "}";
  };
  json actions = json::array();
  for (const auto& a : pipeline.actions)
    actions.push_back(
        {{"name", a.name},
         {"primitive", a.primitive},
         {"params", a.params && a.params.IsMap() ? net::from_yaml(a.params) : json::object()}});
  const json hello = {{"task", pipeline.task},
                      {"entities", pipeline.entity_names()},
                      {"actions", actions},
                      {"robot", json::object()}};
  const std::string h = hello.dump();
  ask(request("hello", h.substr(1, h.size() - 2)));
  ask(request("reset", "\"seed\":0"));
  const std::string action = "\"action\":\"move_to_trash\"";
  ask(request("start", action));
  TickTexts t;
  t.requests = {request("observe", "\"entities\":" + json(pipeline.entity_names()).dump()),
                request("status", action), request("step", "\"dt\":0.03333333333333333")};
  for (int i = 0; i < 3; ++i) t.replies[i] = ask(t.requests[i]);
  ask(request("bye", ""));
  return t;
}

/// A ROUTER in a child process that answers the k-th request with
/// `replies[k % 3]`, reading nothing of it: the robot side at no cost.
class BarePeer {
 public:
  BarePeer(const TickTexts& texts, const std::string& address) {
    int up[2];
    if (pipe(up) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      close(up[0]);
      // A new context in the child; nothing of the parent's ZeroMQ state is
      // touched (its I/O threads were not forked).
      int code = 0;
      try {
        net::Socket router(ZMQ_ROUTER);
        const std::string endpoint = router.bind(address) + "\n";
        if (write(up[1], endpoint.data(), endpoint.size()) < 0) _exit(1);
        std::vector<std::string> envelope;
        std::string text;
        for (std::size_t k = 0;; ++k) {
          while (!router.receive_from(envelope, text, 1000))
            if (getppid() == 1) _exit(0);  // the bench is gone
          router.send_to(envelope, texts.replies[k % 3], 1000);
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "bare peer: %s\n", e.what());
        code = 1;
      }
      _exit(code);
    }
    close(up[1]);
    char buf[512];
    std::size_t n = 0;
    while (n < sizeof buf) {
      const ssize_t r = read(up[0], buf + n, sizeof buf - n);
      if (r <= 0) break;
      n += static_cast<std::size_t>(r);
      if (buf[n - 1] == '\n') break;
    }
    close(up[0]);
    if (n == 0 || buf[n - 1] != '\n') throw std::runtime_error("the bare peer did not bind");
    endpoint_.assign(buf, n - 1);
  }
  ~BarePeer() {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  BarePeer(const BarePeer&) = delete;
  BarePeer& operator=(const BarePeer&) = delete;
  const std::string& endpoint() const { return endpoint_; }

 private:
  pid_t pid_ = -1;
  std::string endpoint_;
};

/// The recorded texts of a tick (from a serve-backend that is gone once
/// they are recorded), over the transport of `tcp`.
TickTexts tick_texts(bool tcp) {
  static const Pipeline pipeline = load_pipeline(trash_file(), nullptr);
  test::RobotProcess robot(trash_file(), tcp ? "tcp://127.0.0.1:*" : "ipc://" + socket_file("rec"));
  return record_tick(pipeline, robot.endpoint());
}

/// The three bare round trips of a tick.
struct BareClient {
  explicit BareClient(const std::string& endpoint) : socket(ZMQ_REQ) { socket.connect(endpoint); }
  void tick(const TickTexts& texts) {
    for (const auto& request : texts.requests) {
      if (!socket.send(request, 5000) || !socket.receive(reply, 5000))
        throw std::runtime_error("the bare peer did not answer");
      benchmark::DoNotOptimize(reply.data());
    }
  }
  net::Socket socket;
  std::string reply;
};

void BM_BareZmqRoundTrips(benchmark::State& state) {
  const bool tcp = state.range(0) == 0;
  const TickTexts texts = tick_texts(tcp);
  BarePeer peer(texts, tcp ? "tcp://127.0.0.1:*" : "ipc://" + socket_file("bare"));
  BareClient client(peer.endpoint());
  const double p0 = process_cpu_seconds();
  for (auto _ : state) client.tick(texts);
  state.counters["proc_cpu_us"] =
      (process_cpu_seconds() - p0) / static_cast<double>(state.iterations()) * 1e6;
  std::size_t bytes = 0;
  for (int i = 0; i < 3; ++i) bytes += texts.requests[i].size() + texts.replies[i].size();
  state.counters["bytes/tick"] = static_cast<double>(bytes);
  state.SetLabel(std::string(tcp ? "tcp loopback" : "ipc") + ", 3 round trips");
}
BENCHMARK(BM_BareZmqRoundTrips)->Arg(0)->Arg(1)->UseRealTime()->Unit(benchmark::kMicrosecond);

/// The client's own work in a tick without the sockets: the three recorded
/// replies read by net_backend's reply reader.
void BM_ReadTickReplies(benchmark::State& state) {
  const TickTexts texts = tick_texts(false);
  const net::ReplyKind kinds[3] = {net::ReplyKind::Observe, net::ReplyKind::Status,
                                   net::ReplyKind::Time};
  for (auto _ : state)
    for (int i = 0; i < 3; ++i) {
      net::Reply r = net::read_reply(texts.replies[i], kinds[i]);
      benchmark::DoNotOptimize(r.poses.data());
    }
  state.SetLabel("observe + status + step replies");
}
BENCHMARK(BM_ReadTickReplies)->Unit(benchmark::kMicrosecond);

/// A net_backend tick and the three bare round trips of the same texts,
/// alternated: `ratio` is tick over bare (wall), `client_cpu_us` the
/// client thread's CPU per tick, `bare_cpu_us` the same for the bare trips.
void BM_NetBackendToBareRatio(benchmark::State& state) {
  const bool tcp = state.range(0) == 0;
  const TickTexts texts = tick_texts(tcp);
  BarePeer peer(texts, tcp ? "tcp://127.0.0.1:*" : "ipc://" + socket_file("bare"));
  BareClient bare(peer.endpoint());
  NetRig rig(tcp);
  double net_wall = 0, bare_wall = 0, net_cpu = 0, bare_cpu = 0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    double c0 = thread_cpu_seconds();
    rig.tick();
    auto t1 = std::chrono::steady_clock::now();
    double c1 = thread_cpu_seconds();
    bare.tick(texts);
    auto t2 = std::chrono::steady_clock::now();
    double c2 = thread_cpu_seconds();
    net_wall += std::chrono::duration<double>(t1 - t0).count();
    bare_wall += std::chrono::duration<double>(t2 - t1).count();
    net_cpu += c1 - c0;
    bare_cpu += c2 - c1;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["ratio"] = net_wall / bare_wall;
  state.counters["tick_us"] = net_wall / n * 1e6;
  state.counters["bare_us"] = bare_wall / n * 1e6;
  state.counters["client_cpu_us"] = net_cpu / n * 1e6;
  state.counters["bare_cpu_us"] = bare_cpu / n * 1e6;
  state.SetLabel(tcp ? "tcp loopback" : "ipc");
}
BENCHMARK(BM_NetBackendToBareRatio)->Arg(0)->Arg(1)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
