// net_backend: a Backend whose world is a robot-side process reached over
// ZeroMQ with the robot protocol (docs/robot-protocol.md). Every request has
// a deadline; a peer that misses it, answers garbage, dies or reports NaN or
// stale poses is a fault: the running action is halted (as far as the peer
// still listens) and ExecutionFault stops the run, so nothing hangs.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "ilbert/backend.hpp"
#include "ilbert/robot_protocol.hpp"
#include "net_backend/reply_reader.hpp"

namespace ilbert::net {

extern const char* const kNetBackendSchema;

class NetBackend : public Backend {
 public:
  NetBackend();
  ~NetBackend() override;

  void configure(const YAML::Node& params, const PluginContext& context) override;
  void bind_actions(const std::vector<ActionSpec>& actions) override;
  void reset(std::uint64_t seed) override;
  PoseFrame observe(const std::vector<std::string>& entities) const override;
  Status start(int action) override;
  /// True if the robot side listed `follow` in its hello reply.
  bool can_follow() const override;
  Status start_following(int action, const Trajectory& trajectory) override;
  MotionLimits motion_limits() const override;
  Status update(int action) override;
  void halt(int action) override;
  void step(double dt) override;
  double time() const override { return time_; }
  std::vector<std::string> facts() const override;

 private:
  /// One request/reply: `fields` are the request's own members, written
  /// out ("\"dt\":0.033"); the reply is read as a reply of `kind`
  /// (read_reply). Any failure is a fault (see fault()); `halted` names the
  /// action a halt request stops, for its error.
  Reply call(const char* op, std::string_view fields, ReplyKind kind, int timeout_ms,
             const std::string& halted = {}) const;
  /// Connects and says hello (binding the actions) on first use.
  void ensure_session() const;
  /// A request outside call() (the halt after a fault, the bye): its reply
  /// (`error` set for garbage), or nullopt without one in time.
  std::optional<Reply> request_quietly(const char* op, std::string_view fields,
                                       int timeout_ms) const;
  /// The request's text: the envelope with `id`, then `fields`.
  std::string request_text(const char* op, long id, std::string_view fields) const;
  /// Halts the running action if the peer still answers, then throws.
  [[noreturn]] void fault(const std::string& what) const;
  const std::string& action_name(int action) const;

  mutable bool follow_ = false;
  mutable MotionLimits limits_;
  std::string address_;
  int request_timeout_ms_ = 1000;
  int hello_timeout_ms_ = 10000;
  int halt_timeout_ms_ = 300;
  double max_pose_age_ = 0.5;
  YAML::Node robot_;
  SourceLocation where_;
  std::string task_;
  std::vector<std::string> entities_;
  std::vector<ActionSpec> actions_;
  std::vector<std::string> action_fields_;        // per action: "\"action\":\"NAME\""
  mutable std::string observe_fields_;            // the last observe's entities, written out
  mutable std::vector<std::string> observed_;     // ... and as they were asked for
  std::optional<Eigen::AlignedBox3d> workspace_;  // the world's, if the pipeline has one

  mutable std::unique_ptr<Socket> socket_;
  mutable bool session_ = false;
  mutable bool faulted_ = false;
  mutable long next_id_ = 1;
  mutable double time_ = 0.0;
  mutable int active_ = -1;  // the action started and not yet ended or halted
};

}  // namespace ilbert::net
