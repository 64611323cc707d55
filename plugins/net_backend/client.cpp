#include "net_backend/client.hpp"

#include <spdlog/spdlog.h>
#include <zmq.h>

#include <algorithm>
#include <charconv>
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
      request_quietly("bye", "", halt_timeout_ms_);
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

void NetBackend::bind_actions(const std::vector<ActionSpec>& actions) {
  actions_ = actions;
  // Written once: a tick's requests are then a few appends.
  action_fields_.clear();
  for (const auto& a : actions_) action_fields_.push_back("\"action\":" + json(a.name).dump());
}

const std::string& NetBackend::action_name(int action) const {
  if (action < 0 || action >= static_cast<int>(actions_.size()))
    throw LogicError("net_backend: action index " + std::to_string(action) + " is not bound");
  return actions_[action].name;
}

std::string NetBackend::request_text(const char* op, long id, std::string_view fields) const {
  std::string text = "{\"ilbert_robot\":" + std::to_string(kProtocolVersion) +
                     ",\"id\":" + std::to_string(id) + ",\"op\":\"" + op + "\"";
  if (!fields.empty()) text.append(",").append(fields);
  text += '}';
  return text;
}

std::optional<Reply> NetBackend::request_quietly(const char* op, std::string_view fields,
                                                 int timeout_ms) const {
  std::string reply;
  if (!socket_->send(request_text(op, next_id_++, fields), timeout_ms) ||
      !socket_->receive(reply, timeout_ms))
    return std::nullopt;
  try {
    return read_reply(reply, ReplyKind::Time);
  } catch (const ProtocolError& e) {
    Reply garbage;
    garbage.error = std::string("garbage: ") + e.what();
    return garbage;
  }
}

void NetBackend::fault(const std::string& what) const {
  faulted_ = true;
  std::string halted;
  if (active_ >= 0 && socket_) {
    const std::string name = actions_[active_].name;
    const std::string fields = action_fields_[active_];
    active_ = -1;
    std::optional<Reply> reply;
    try {
      reply = request_quietly("halt", fields, halt_timeout_ms_);
    } catch (const std::exception&) {
    }
    if (!reply)
      halted = "; halt of " + name + " not confirmed (no reply)";
    else if (reply->error)
      halted = "; halt of " + name + " failed: " + *reply->error;
    else
      halted = "; " + name + " halted";
  }
  throw ExecutionFault(ExecutionFault::Kind::Backend,
                       "net_backend " + address_ + ": " + what + halted);
}

Reply NetBackend::call(const char* op, std::string_view fields, ReplyKind kind, int timeout_ms,
                       const std::string& halted) const {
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
  if (!socket_->send(request_text(op, id, fields), timeout_ms))
    fault(std::string("could not send '") + op + "' within " + std::to_string(timeout_ms) + " ms");
  std::string text;
  if (!socket_->receive(text, timeout_ms))
    fault(std::string("no reply to '") + op + "' (request " + std::to_string(id) + ") within " +
          std::to_string(timeout_ms) + " ms");
  Reply msg;
  try {
    msg = read_reply(text, kind);  // bounded size and nesting, every field checked as read
  } catch (const ProtocolError& e) {
    fault(std::string("garbage in reply to '") + op + "': " + e.what());
  }
  if (msg.id != id)
    fault("reply to request " + std::to_string(msg.id) + " where " + std::to_string(id) +
          " was due");
  if (msg.error) {
    const std::string& error = *msg.error;
    if (std::string_view(op) == "hello") {  // the robot side rejected our params or actions
      throw InputError(msg.where ? *msg.where : where_, "robot side at " + address_ + ": " + error);
    }
    if (!halted.empty()) fault("halt of " + halted + " failed: " + error);
    fault(std::string("the robot side failed '") + op + "': " + error);
  }
  const double t = msg.time.value_or(time_);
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
  // The members of the object, without its braces.
  const std::string text = hello.dump();
  const Reply reply = call("hello", std::string_view(text).substr(1, text.size() - 2),
                           ReplyKind::Hello, hello_timeout_ms_);
  spdlog::info("net_backend: {} serves {}", address_, reply.backend);
  follow_ = std::find(reply.ops.begin(), reply.ops.end(), "follow") != reply.ops.end();
  limits_ = MotionLimits{reply.max_speed, reply.max_acceleration, reply.max_aperture_speed};
  session_ = true;
}

void NetBackend::reset(std::uint64_t seed) {
  ensure_session();
  active_ = -1;
  time_ = 0.0;  // a new episode may restart the robot's clock
  call("reset", "\"seed\":" + std::to_string(seed), ReplyKind::Time, request_timeout_ms_);
}

PoseFrame NetBackend::observe(const std::vector<std::string>& entities) const {
  ensure_session();
  if (entities != observed_) {  // a tick asks for the same entities every time
    observed_ = entities;
    observe_fields_ = "\"entities\":" + json(entities).dump();
  }
  const Reply reply = call("observe", observe_fields_, ReplyKind::Observe, request_timeout_ms_);
  if (reply.poses.size() != entities.size() || reply.stamps.size() != entities.size())
    fault("observe answered " + std::to_string(reply.poses.size()) + " poses and " +
          std::to_string(reply.stamps.size()) + " stamps for " + std::to_string(entities.size()) +
          " entities");
  PoseFrame frame;
  frame.entities = entities;
  frame.poses.reserve(entities.size());
  for (size_t i = 0; i < entities.size(); ++i) {
    Pose p;
    if (const auto& v = reply.poses[i]) {
      const auto& x = *v;
      p.position = Eigen::Vector3d(x[0], x[1], x[2]);
      p.orientation = Eigen::Quaterniond(x[6], x[3], x[4], x[5]);
      const double n = p.orientation.norm();
      if (std::abs(n - 1.0) > 1e-3)
        fault("pose of " + entities[i] + " has a quaternion of norm " + std::to_string(n));
      if (workspace_ && !workspace_->contains(p.position)) {
        const auto v3 = [](const Eigen::Vector3d& x) {
          return "(" + format_double(x.x()) + ", " + format_double(x.y()) + ", " +
                 format_double(x.z()) + ")";
        };
        fault("pose of " + entities[i] + " at " + v3(p.position) +
              " is outside the world's workspace " + v3(workspace_->min()) + " to " +
              v3(workspace_->max()));
      }
      const double age = time_ - reply.stamps[i];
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
  const Status s =
      call("start", action_fields_[action], ReplyKind::Status, request_timeout_ms_).status;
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
  const json fields = {{"action", name},
                       {"follow", 1},
                       {"motion", trajectory.motion},
                       {"frame", trajectory.frame},
                       {"hand", trajectory.hand},
                       {"waypoints", points}};
  const std::string text = fields.dump();  // the members, without the braces
  const Status s = call("follow", std::string_view(text).substr(1, text.size() - 2),
                        ReplyKind::Status, request_timeout_ms_)
                       .status;
  if (s == Status::Idle) fault("the robot side answered 'idle' to the follow of " + name);
  if (s != Status::Running) active_ = -1;
  return s;
}

Status NetBackend::update(int action) {
  const std::string& name = action_name(action);
  const Status s =
      call("status", action_fields_[action], ReplyKind::Status, request_timeout_ms_).status;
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
  call("halt", action_fields_[action], ReplyKind::Time, request_timeout_ms_, name);
}

void NetBackend::step(double dt) {
  // Shortest text that reads back as the same double; a NaN or infinity is
  // written null, which the robot side refuses (as JSON encoders write it).
  char buf[64] = "\"dt\":";
  const std::size_t head = std::char_traits<char>::length(buf);
  std::string_view fields;
  if (std::isfinite(dt)) {
    const auto r = std::to_chars(buf + head, buf + sizeof buf, dt);
    fields = std::string_view(buf, static_cast<std::size_t>(r.ptr - buf));
  } else {
    fields = "\"dt\":null";
  }
  call("step", fields, ReplyKind::Time, request_timeout_ms_);
}

std::vector<std::string> NetBackend::facts() const {
  return call("facts", "", ReplyKind::Facts, request_timeout_ms_).facts;
}

}  // namespace ilbert::net
