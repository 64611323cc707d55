#include "net_backend/client.hpp"

#include <spdlog/spdlog.h>
#include <zmq.h>

#include <cmath>
#include <optional>

#include "ilbert/bt_export.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert/world.hpp"

namespace ilbert::net {

using json = nlohmann::json;

const char* const kNetBackendSchema = R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "title": "net_backend params",
  "description": "A robot-side process reached over ZeroMQ with the robot protocol (docs/robot-protocol.md), e.g. `ilbert serve-backend`.",
  "type": "object",
  "additionalProperties": false,
  "required": ["address"],
  "properties": {
    "address": {"description": "ZeroMQ endpoint of the robot-side process, e.g. tcp://robot:5555 or ipc:///run/robot.sock.", "type": "string", "minLength": 1},
    "request_timeout_ms": {"description": "Deadline of every request but hello: a reply later than this is a fault (the run is halted).", "type": "integer", "minimum": 1, "default": 1000},
    "hello_timeout_ms": {"description": "Deadline of the first request, which lets the robot side set up its backend.", "type": "integer", "minimum": 1, "default": 10000},
    "halt_timeout_ms": {"description": "Deadline of the halt sent after a fault.", "type": "integer", "minimum": 1, "default": 300},
    "max_pose_age_s": {"description": "A pose stamped longer ago than this (robot clock) is stale: a fault.", "type": "number", "exclusiveMinimum": 0, "default": 0.5},
    "robot": {"description": "Params for the robot side's own backend, sent with hello (serve-backend merges them over its pipeline's stages.backend.params).", "type": "object", "default": {}}
  }
})json";

NetBackend::NetBackend() = default;
NetBackend::~NetBackend() {
  // The robot side frees the session at once (another client may take it),
  // also after a fault, as far as the peer still listens.
  if (socket_ && session_) {
    try {
      request_quietly("bye", json::object(), halt_timeout_ms_);
    } catch (const std::exception&) {
    }
  }
}

void NetBackend::configure(const YAML::Node& params, const PluginContext& context) {
  address_ = params["address"].as<std::string>();
  // Checked without connecting, so `ilbert validate` refuses it (ZeroMQ would
  // take tcp://host:99999 as port 34463, or fail only at the first request).
  if (const std::string problem = address_problem(address_, false); !problem.empty())
    throw InputError(context.where, "net_backend address: " + problem);
  request_timeout_ms_ = params["request_timeout_ms"].as<int>();
  hello_timeout_ms_ = params["hello_timeout_ms"].as<int>();
  halt_timeout_ms_ = params["halt_timeout_ms"].as<int>();
  max_pose_age_ = params["max_pose_age_s"].as<double>();
  robot_.reset(YAML::Clone(params["robot"]));
  where_ = context.where;
  if (context.pipeline) {
    task_ = context.pipeline->task;
    entities_ = context.pipeline->entity_names();
    // Every pose must lie in the world's workspace: a robot reporting one
    // 25 m away is faulty, and its value must not reach the conditions.
    if (!context.pipeline->world.empty()) {
      const World world = World::load(context.pipeline->world);
      workspace_ = world.workspace;
    }
  }
}

void NetBackend::bind_actions(const std::vector<ActionSpec>& actions) { actions_ = actions; }

const std::string& NetBackend::action_name(int action) const {
  if (action < 0 || action >= static_cast<int>(actions_.size()))
    throw LogicError("net_backend: action index " + std::to_string(action) + " is not bound");
  return actions_[action].name;
}

std::optional<json> NetBackend::request_quietly(const std::string& op, json payload,
                                                int timeout_ms) const {
  payload["ilbert_robot"] = kProtocolVersion;
  payload["id"] = next_id_++;
  payload["op"] = op;
  std::string reply;
  if (!socket_->send(payload.dump(), timeout_ms) || !socket_->receive(reply, timeout_ms))
    return std::nullopt;
  try {
    return parse_json(reply);
  } catch (const ProtocolError& e) {
    return json{{"error", std::string("garbage: ") + e.what()}};
  }
}

void NetBackend::fault(const std::string& what) const {
  faulted_ = true;
  std::string halted;
  if (active_ >= 0 && socket_) {
    const std::string name = actions_[active_].name;
    active_ = -1;
    std::optional<json> reply;
    try {
      reply = request_quietly("halt", {{"action", name}}, halt_timeout_ms_);
    } catch (const std::exception&) {
    }
    if (!reply)
      halted = "; halt of " + name + " not confirmed (no reply)";
    else if (reply->contains("error"))
      halted = "; halt of " + name + " failed: " + reply->value("error", std::string("?"));
    else
      halted = "; " + name + " halted";
  }
  throw ExecutionFault(ExecutionFault::Kind::Backend,
                       "net_backend " + address_ + ": " + what + halted);
}

json NetBackend::call(const std::string& op, json payload, const std::string& reply_def,
                      int timeout_ms) const {
  if (faulted_) fault("the robot side failed earlier in this run");
  if (!socket_) {
    auto socket = std::make_unique<Socket>(ZMQ_REQ);
    try {
      socket->connect(address_);
    } catch (const EnvironmentError& e) {  // an address this machine cannot use now
      throw EnvironmentError(where_, "net_backend: " + e.message());
    } catch (const InputError& e) {
      throw InputError(where_, "net_backend: " + e.message());
    }
    socket_ = std::move(socket);
  }
  const long id = next_id_++;
  payload["ilbert_robot"] = kProtocolVersion;
  payload["id"] = id;
  payload["op"] = op;
  if (!socket_->send(payload.dump(), timeout_ms))
    fault("could not send '" + op + "' within " + std::to_string(timeout_ms) + " ms");
  std::string text;
  if (!socket_->receive(text, timeout_ms))
    fault("no reply to '" + op + "' (request " + std::to_string(id) + ") within " +
          std::to_string(timeout_ms) + " ms");
  json msg;
  try {
    msg = parse_json(text);  // bounded nesting, before anything recurses
    check_text(text, {msg.contains("error") ? "reply_error" : reply_def});
  } catch (const ProtocolError& e) {
    fault("garbage in reply to '" + op + "': " + e.what());
  }
  if (msg["id"].get<long>() != id)
    fault("reply to request " + std::to_string(msg["id"].get<long>()) + " where " +
          std::to_string(id) + " was due");
  if (msg.contains("error")) {
    const std::string error = msg["error"].get<std::string>();
    if (op == "hello") {  // the robot side rejected our params or actions: bad input
      SourceLocation w = msg.contains("where") ? where_from_json(msg["where"]) : where_;
      throw InputError(w, "robot side at " + address_ + ": " + error);
    }
    if (op == "halt")
      fault("halt of " + payload["action"].get<std::string>() + " failed: " + error);
    fault("the robot side failed '" + op + "': " + error);
  }
  const double t = msg.value("time", time_);
  if (t + 1e-9 < time_)
    fault("the robot clock went back from " + std::to_string(time_) + " to " + std::to_string(t));
  time_ = t;
  return msg;
}

void NetBackend::ensure_session() const {
  if (session_) return;
  json actions = json::array();
  for (const auto& a : actions_)
    actions.push_back(
        {{"name", a.name},
         {"primitive", a.primitive},
         {"params", a.params && a.params.IsMap() ? from_yaml(a.params) : json::object()},
         {"where", where_to_json(a.where)}});
  json hello = {{"task", task_},
                {"entities", entities_},
                {"actions", actions},
                {"robot", robot_ && robot_.IsMap() ? from_yaml(robot_) : json::object()},
                {"where", where_to_json(where_)}};
  const json reply = call("hello", hello, "reply_hello", hello_timeout_ms_);
  spdlog::info("net_backend: {} serves {}", address_, reply["backend"].get<std::string>());
  follow_ = false;
  for (const auto& op : reply.value("ops", json::array())) follow_ = follow_ || op == "follow";
  const json limits = reply.value("limits", json::object());
  limits_ = MotionLimits{limits.value("max_speed", 0.0), limits.value("max_acceleration", 0.0),
                         limits.value("max_aperture_speed", 0.0)};
  session_ = true;
}

void NetBackend::reset(std::uint64_t seed) {
  ensure_session();
  active_ = -1;
  time_ = 0.0;  // a new episode may restart the robot's clock
  call("reset", {{"seed", seed}}, "reply_time", request_timeout_ms_);
}

PoseFrame NetBackend::observe(const std::vector<std::string>& entities) const {
  ensure_session();
  const json reply =
      call("observe", {{"entities", entities}}, "reply_observe", request_timeout_ms_);
  const json& poses = reply["poses"];
  const json& stamps = reply["stamps"];
  if (poses.size() != entities.size() || stamps.size() != entities.size())
    fault("observe answered " + std::to_string(poses.size()) + " poses and " +
          std::to_string(stamps.size()) + " stamps for " + std::to_string(entities.size()) +
          " entities");
  PoseFrame frame;
  frame.entities = entities;
  for (size_t i = 0; i < entities.size(); ++i) {
    Pose p = pose_from_json(poses[i]);
    if (!poses[i].is_null()) {
      const double n = p.orientation.norm();
      if (std::abs(n - 1.0) > 1e-3)
        fault("pose of " + entities[i] + " has a quaternion of norm " + std::to_string(n));
      if (workspace_ && !workspace_->contains(p.position)) {
        const auto v = [](const Eigen::Vector3d& x) {
          return "(" + format_double(x.x()) + ", " + format_double(x.y()) + ", " +
                 format_double(x.z()) + ")";
        };
        fault("pose of " + entities[i] + " at " + v(p.position) +
              " is outside the world's workspace " + v(workspace_->min()) + " to " +
              v(workspace_->max()));
      }
      const double age = time_ - stamps[i].get<double>();
      if (age > max_pose_age_)
        fault("stale pose of " + entities[i] + ": measured " + std::to_string(age) +
              " s ago (max_pose_age_s " + std::to_string(max_pose_age_) + ")");
    }
    frame.poses.push_back(p);
  }
  return frame;
}

Status NetBackend::start(int action) {
  ensure_session();
  const std::string& name = action_name(action);
  active_ = action;
  const json reply = call("start", {{"action", name}}, "reply_status", request_timeout_ms_);
  const Status s = parse_status(reply["status"].get<std::string>());
  if (s == Status::Idle) fault("the robot side answered 'idle' to the start of " + name);
  if (s != Status::Running) active_ = -1;
  return s;
}

bool NetBackend::can_follow() const {
  ensure_session();
  return follow_;
}

MotionLimits NetBackend::motion_limits() const {
  ensure_session();
  return limits_;
}

Status NetBackend::start_following(int action, const Trajectory& trajectory) {
  ensure_session();
  if (!follow_) return start(action);
  const std::string& name = action_name(action);
  json points = json::array();
  for (const auto& w : trajectory.points)
    points.push_back({w.t, w.position.x(), w.position.y(), w.position.z(),
                      std::isfinite(w.aperture) ? json(w.aperture) : json(nullptr)});
  active_ = action;
  const json reply = call("follow",
                          {{"action", name},
                           {"follow", 1},
                           {"motion", trajectory.motion},
                           {"frame", trajectory.frame},
                           {"hand", trajectory.hand},
                           {"waypoints", points}},
                          "reply_status", request_timeout_ms_);
  const Status s = parse_status(reply["status"].get<std::string>());
  if (s == Status::Idle) fault("the robot side answered 'idle' to the follow of " + name);
  if (s != Status::Running) active_ = -1;
  return s;
}

Status NetBackend::update(int action) {
  const std::string& name = action_name(action);
  const json reply = call("status", {{"action", name}}, "reply_status", request_timeout_ms_);
  const Status s = parse_status(reply["status"].get<std::string>());
  // The action was started: `idle` means the robot side lost it (restarted,
  // or another session replaced ours). The robot may still move: halt.
  if (s == Status::Idle) {
    active_ = action;
    fault("the robot side reports " + name + " idle (never started) while it runs");
  }
  if (s != Status::Running && active_ == action) active_ = -1;
  return s;
}

void NetBackend::halt(int action) {
  const std::string& name = action_name(action);
  if (active_ == action) active_ = -1;
  if (faulted_) return;  // fault() already sent the halt the peer could still take
  call("halt", {{"action", name}}, "reply_time", request_timeout_ms_);
}

void NetBackend::step(double dt) { call("step", {{"dt", dt}}, "reply_time", request_timeout_ms_); }

std::vector<std::string> NetBackend::facts() const {
  const json reply = call("facts", json::object(), "reply_facts", request_timeout_ms_);
  return reply["facts"].get<std::vector<std::string>>();
}

}  // namespace ilbert::net
