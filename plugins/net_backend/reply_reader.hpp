// The client's reader of robot protocol replies (docs/robot-protocol.md): the
// reply text read once, left to right, straight into a typed Reply, every
// field checked as it is read against what schemas/robot_protocol.schema.json
// says of it. No document tree, no generic schema walk, no re-serialisation:
// a tick's three replies cost microseconds, not the hundreds the generic
// validator took. The schema file stays the contract; tests/unit/
// test_reply_reader.cpp holds this reader to its examples and
// counter-examples.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ilbert/error.hpp"
#include "ilbert/status.hpp"

namespace ilbert::net {

/// A reply longer than this is refused before it is read (a robot's reply
/// is a few hundred bytes per entity observed).
inline constexpr std::size_t kMaxReplyBytes = 1 << 20;
/// Elements of one array in a reply at most (poses, stamps, facts).
inline constexpr std::size_t kMaxReplyItems = 65536;

/// The reply an op expects: its schema definition is `reply_<kind>`.
enum class ReplyKind { Hello, Time, Observe, Status, Facts };
/// "reply_hello", "reply_time" ...
const char* reply_definition(ReplyKind kind);

/// One reply, read. `error` set: an error reply (reply_error), and only
/// `id`, `error` and `where` mean anything.
struct Reply {
  long long id = 0;
  std::optional<std::string> error;
  std::optional<SourceLocation> where;
  std::optional<double> time;
  std::string backend;           // hello
  std::vector<std::string> ops;  // hello: the optional ops served (follow)
  /// hello: what learned motions are time-scaled to (0: not said).
  double max_speed = 0, max_acceleration = 0, max_aperture_speed = 0;
  Status status = Status::Idle;  // start, status
  /// observe: per entity [x, y, z, qx, qy, qz, qw], or nullopt when unseen.
  std::vector<std::optional<std::array<double, 7>>> poses;
  std::vector<double> stamps;      // observe
  std::vector<std::string> facts;  // facts
};

/// Reads `text` as a reply of `kind` (or an error reply: any reply with an
/// `error` member); throws ProtocolError saying what breaks the protocol:
/// not a JSON object, nesting deeper than kMaxMessageDepth, longer than
/// kMaxReplyBytes, more than kMaxReplyItems items in an array, or a field
/// missing or of the wrong type or value ("reply_observe breaks the protocol
/// schema: ..."). Members the definition does not name are skipped (the
/// schema allows them: a newer peer may add some).
Reply read_reply(std::string_view text, ReplyKind kind);

}  // namespace ilbert::net
