// How deep JSON text nests, counted before it is parsed: a recursive reader
// (nlohmann's parser, destructor and writer, YAML, the schema validator) must
// never see input nested deeper than its caller allows (history lines, web
// bodies, robot protocol messages).
#pragma once

#include <limits>
#include <string_view>

namespace ilbert {

/// The deepest nesting of arrays and objects in `text` (brackets inside
/// strings skipped), counting no further than `limit + 1`: linear, no
/// recursion, nothing allocated.
int json_depth(std::string_view text, int limit = std::numeric_limits<int>::max());

}  // namespace ilbert
