#include "ilbert/robot_server.hpp"

#include <spdlog/spdlog.h>
#include <zmq.h>

#include <chrono>
#include <cmath>
#include <vector>

namespace ilbert::net {

using json = nlohmann::json;

namespace {

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

RobotServer::RobotServer(BackendFactory factory, RobotServerOptions options)
    : factory_(std::move(factory)), options_(std::move(options)) {}

RobotServer::~RobotServer() = default;

std::string RobotServer::bind() {
  socket_ = std::make_unique<Socket>(ZMQ_ROUTER);
  // Far beyond the bound a reply names: not even read, the sender dropped.
  socket_->set_max_message(static_cast<std::int64_t>(options_.max_request_bytes) * 16);
  return socket_->bind(options_.bind);
}

void RobotServer::serve(const std::atomic<bool>& stop) {
  if (!socket_) bind();
  last_request_ms_ = now_ms();
  while (!stop.load()) {
    std::vector<std::string> envelope;
    std::string request;
    if (!socket_->receive_from(envelope, request, 100)) {
      watchdog();
      continue;
    }
    const std::string reply = handle(request, envelope.front());
    // A reply to a client gone meanwhile is dropped (linger 0).
    socket_->send_to(envelope, reply, 1000);
    // Requests of other clients (refused) must not keep the owner's
    // watchdog from firing.
    watchdog();
  }
  if (backend_ && running_ >= 0) backend_->halt(running_);
}

void RobotServer::watchdog() {
  if (!backend_ || running_ < 0 || now_ms() - last_request_ms_ < options_.watchdog_ms) return;
  spdlog::warn("client silent for {} ms: halting {}", now_ms() - last_request_ms_,
               actions_[running_]);
  try {
    backend_->halt(running_);
  } catch (const std::exception& e) {
    spdlog::error("halt failed: {}", e.what());
  }
  running_ = -1;
}

std::string RobotServer::handle(const std::string& text, const std::string& peer) {
  ++requests_;
  json id = nullptr;
  try {
    // Bounded before anything reads it: a 50 MB hello costs a comparison.
    if (text.size() > options_.max_request_bytes)
      throw std::runtime_error("request of " + std::to_string(text.size()) +
                               " bytes refused: a request is at most " +
                               std::to_string(options_.max_request_bytes) + " bytes");
    json req = parse_json(text);
    // The id, if it is one, before the schema: an error reply names the
    // request it answers.
    if (req.contains("id") && req["id"].is_number_unsigned()) id = req["id"];
    const std::string op =
        req.contains("op") && req["op"].is_string() ? req["op"].get<std::string>() : "";
    std::vector<std::string> defs = {"request"};
    if (const std::string def = request_definition(op); !def.empty()) defs.push_back(def);
    check_text(text, defs);
    const std::int64_t now = now_ms();
    if (owned_ && peer != owner_) {
      const std::int64_t silent = now - last_request_ms_;
      if (silent < options_.owner_timeout_ms)
        throw std::runtime_error("busy: another client owns this robot session (silent for " +
                                 std::to_string(silent) + " ms; it is free after its bye or " +
                                 std::to_string(options_.owner_timeout_ms) + " ms of silence)");
      if (op != "hello")
        throw std::runtime_error("'" + op + "' without a session of this client: say hello first");
      spdlog::warn("the owner of the session was silent for {} ms: a new client takes it", silent);
    }
    if (!owned_ && op != "hello" && op != "bye")
      throw std::runtime_error("'" + op + "' before hello");
    json reply = dispatch(req);
    if (op == "hello") {
      owned_ = true;
      owner_ = peer;
    } else if (op == "bye") {
      owned_ = false;
    }
    last_request_ms_ = now_ms();
    reply["ilbert_robot"] = kProtocolVersion;
    reply["id"] = id;
    return reply.dump();
  } catch (const InputError& e) {
    json reply = {{"ilbert_robot", kProtocolVersion},
                  {"id", id.is_null() ? json(0) : id},
                  {"error", e.message()}};
    if (!e.where().file.empty()) reply["where"] = where_to_json(e.where());
    return reply.dump();
  } catch (const std::exception& e) {
    return json({{"ilbert_robot", kProtocolVersion},
                 {"id", id.is_null() ? json(0) : id},
                 {"error", e.what()}})
        .dump();
  }
}

int RobotServer::action_index(const std::string& name) const {
  for (size_t i = 0; i < actions_.size(); ++i)
    if (actions_[i] == name) return static_cast<int>(i);
  throw std::runtime_error("unknown action '" + name + "' (not bound by hello)");
}

json RobotServer::dispatch(const json& req) {
  const std::string op = req["op"].get<std::string>();
  if (op == "hello") {
    std::vector<ActionSpec> actions;
    for (const auto& a : req["actions"]) {
      ActionSpec spec;
      spec.name = a["name"].get<std::string>();
      spec.primitive = a["primitive"].get<std::string>();
      spec.params = to_yaml(a["params"]);
      spec.where = where_from_json(a.value("where", json::object()));
      actions.push_back(std::move(spec));
    }
    if (backend_ && running_ >= 0) backend_->halt(running_);
    backend_.reset();
    running_ = -1;
    actions_.clear();
    backend_ = factory_(to_yaml(req["robot"]), actions,
                        where_from_json(req.value("where", json::object())));
    for (const auto& a : actions) actions_.push_back(a.name);
    spdlog::info("hello: task {}, {} actions", req["task"].get<std::string>(), actions_.size());
    json reply = {{"backend", options_.name}, {"time", backend_->time()}};
    if (backend_->can_follow()) {
      const MotionLimits l = backend_->motion_limits();
      reply["ops"] = json::array({"follow"});
      reply["limits"] = {{"max_speed", l.max_speed},
                         {"max_acceleration", l.max_acceleration},
                         {"max_aperture_speed", l.max_aperture_speed}};
    }
    return reply;
  }
  if (op == "bye") {
    if (backend_ && running_ >= 0) backend_->halt(running_);
    running_ = -1;
    return {{"time", backend_ && owned_ ? backend_->time() : 0.0}};
  }
  if (!backend_) throw std::runtime_error("'" + op + "' before hello");
  if (op == "reset") {
    running_ = -1;
    backend_->reset(req["seed"].get<std::uint64_t>());
    return {{"time", backend_->time()}};
  }
  if (op == "observe") {
    const PoseFrame frame = backend_->observe(req["entities"].get<std::vector<std::string>>());
    json poses = json::array(), stamps = json::array();
    for (const auto& p : frame.poses) {
      poses.push_back(pose_to_json(p));
      stamps.push_back(backend_->time());  // a simulator measures every pose now
    }
    return {{"time", backend_->time()}, {"poses", poses}, {"stamps", stamps}};
  }
  if (op == "start" || op == "status" || op == "halt") {
    const int a = action_index(req["action"].get<std::string>());
    if (op == "halt") {
      backend_->halt(a);
      if (running_ == a) running_ = -1;
      return {{"time", backend_->time()}};
    }
    const Status s = op == "start" ? backend_->start(a) : backend_->update(a);
    running_ = s == Status::Running ? a : (running_ == a ? -1 : running_);
    return {{"status", status_text(s)}, {"time", backend_->time()}};
  }
  if (op == "follow") {
    if (!backend_->can_follow())
      throw std::runtime_error("this robot side cannot follow a trajectory");
    const int a = action_index(req["action"].get<std::string>());
    Trajectory t;
    t.action = req["action"].get<std::string>();
    t.motion = req["motion"].get<std::string>();
    t.frame = req["frame"].get<std::string>();
    t.hand = req["hand"].get<std::string>();
    for (const auto& w : req["waypoints"])
      t.points.push_back(Waypoint{w[0].get<double>(),
                                  {w[1].get<double>(), w[2].get<double>(), w[3].get<double>()},
                                  w[4].is_null() ? std::nan("") : w[4].get<double>()});
    const Status s = backend_->start_following(a, t);
    running_ = s == Status::Running ? a : (running_ == a ? -1 : running_);
    return {{"status", status_text(s)}, {"time", backend_->time()}};
  }
  if (op == "step") {
    backend_->step(req["dt"].get<double>());
    return {{"time", backend_->time()}};
  }
  if (op == "facts") return {{"facts", backend_->facts()}};
  throw std::runtime_error("unknown op '" + op + "'");
}

}  // namespace ilbert::net
