// The result of ticking a node or updating an action.
#pragma once

namespace ilbert {

enum class Status { Idle, Running, Success, Failure };

const char* status_name(Status s);

}  // namespace ilbert
