#include "net_backend/reply_reader.hpp"

#include <charconv>
#include <cmath>
#include <limits>

#include "ilbert/robot_protocol.hpp"

namespace ilbert::net {

namespace {

std::string shown_start(std::string_view text) {
  std::string shown(text.substr(0, 40));
  for (char& c : shown)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "'" + shown + (text.size() > 40 ? "...'" : "'");
}

/// Not JSON at all (the syntax): reported as such, not as a schema breach.
struct SyntaxError {
  std::string what;
};
/// JSON, but not what the definition says.
struct SchemaError {
  std::string what;
};

/// A cursor over JSON text. Every read checks the syntax of what it reads;
/// skip() steps over a value of any type, counting its nesting (at most
/// kMaxMessageDepth levels with the enclosing object) without recursing.
class Cursor {
 public:
  explicit Cursor(std::string_view text) : s_(text) {}

  void ws() {
    while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\t' || s_[p_] == '\n' || s_[p_] == '\r'))
      ++p_;
  }
  bool at_end() {
    ws();
    return p_ == s_.size();
  }
  char peek() {
    ws();
    return p_ < s_.size() ? s_[p_] : '\0';
  }
  void expect(char c) {
    if (peek() != c) syntax(std::string("'") + c + "' expected");
    ++p_;
  }
  /// Consumes `c` if it is next.
  bool take(char c) {
    if (peek() != c) return false;
    ++p_;
    return true;
  }
  std::size_t pos() const { return p_; }
  void seek(std::size_t p) { p_ = p; }
  [[noreturn]] void syntax(const std::string& what) const {
    throw SyntaxError{what + " at byte " + std::to_string(p_)};
  }

  /// A string (the opening quote next), its escapes decoded, checked to be
  /// UTF-8 without control characters.
  std::string string() {
    expect('"');
    std::string out;
    for (;;) {
      if (p_ >= s_.size()) syntax("unterminated string");
      const unsigned char c = static_cast<unsigned char>(s_[p_]);
      if (c == '"') {
        ++p_;
        return out;
      }
      if (c < 0x20) syntax("control character in a string");
      if (c == '\\') {
        escape(out);
        continue;
      }
      if (c < 0x80) {
        out.push_back(static_cast<char>(c));
        ++p_;
        continue;
      }
      utf8(out);
    }
  }

  /// A number: its value, and whether it is written without fraction or
  /// exponent (an integer as written).
  struct Number {
    double value = 0.0;
    std::string_view text;
  };
  Number number() {
    ws();
    const std::size_t start = p_;
    if (p_ < s_.size() && s_[p_] == '-') ++p_;
    if (p_ >= s_.size() || !digit(s_[p_])) syntax("number expected");
    if (s_[p_] == '0')
      ++p_;
    else
      while (p_ < s_.size() && digit(s_[p_])) ++p_;
    if (p_ < s_.size() && s_[p_] == '.') {
      ++p_;
      if (p_ >= s_.size() || !digit(s_[p_])) syntax("digit expected after '.'");
      while (p_ < s_.size() && digit(s_[p_])) ++p_;
    }
    if (p_ < s_.size() && (s_[p_] == 'e' || s_[p_] == 'E')) {
      ++p_;
      if (p_ < s_.size() && (s_[p_] == '+' || s_[p_] == '-')) ++p_;
      if (p_ >= s_.size() || !digit(s_[p_])) syntax("digit expected in the exponent");
      while (p_ < s_.size() && digit(s_[p_])) ++p_;
    }
    Number n;
    n.text = s_.substr(start, p_ - start);
    const auto r = std::from_chars(n.text.data(), n.text.data() + n.text.size(), n.value);
    // The grammar is JSON's, checked above; what from_chars can still refuse
    // is a magnitude beyond a double (1e999), which no robot measures.
    if (r.ec != std::errc() || !std::isfinite(n.value)) {
      p_ = start;
      syntax("number out of range");
    }
    return n;
  }

  /// true, false or null (whichever `word` is), if next.
  bool literal(std::string_view word) {
    ws();
    if (s_.substr(p_, word.size()) != word) return false;
    p_ += word.size();
    return true;
  }

  /// Steps over one value of any type, checking its syntax. `depth`: the
  /// levels already open around it.
  void skip(int depth) {
    // Without recursion: a stack of what is open is its depth and kinds,
    // one bit per level; kMaxMessageDepth bounds it.
    static_assert(kMaxMessageDepth <= 64);
    std::uint64_t arrays = 0;  // bit i: level i (from the value's own) is an array
    int open = 0;
    for (;;) {
      // A value.
      const char c = peek();
      if (c == '{' || c == '[') {
        if (depth + open + 1 > kMaxMessageDepth)
          throw SyntaxError{"nests deeper than " + std::to_string(kMaxMessageDepth) +
                            " levels of arrays and objects"};
        ++p_;
        const bool array = c == '[';
        arrays = array ? arrays | (std::uint64_t{1} << open) : arrays & ~(std::uint64_t{1} << open);
        ++open;
        if (take(array ? ']' : '}')) {
          --open;
        } else {
          if (!array) {
            string();
            expect(':');
          }
          continue;
        }
      } else if (c == '"') {
        string();
      } else if (c == '-' || digit(c)) {
        number();
      } else if (!literal("true") && !literal("false") && !literal("null")) {
        syntax("value expected");
      }
      // After a value: close what ends here, or go on to the next element.
      for (;;) {
        if (open == 0) return;
        const bool array = arrays & (std::uint64_t{1} << (open - 1));
        if (take(',')) {
          if (!array) {
            string();
            expect(':');
          }
          break;
        }
        expect(array ? ']' : '}');
        --open;
      }
    }
  }

 private:
  static bool digit(char c) { return c >= '0' && c <= '9'; }

  unsigned hex4() {
    if (p_ + 4 > s_.size()) syntax("short \\u escape");
    unsigned v = 0;
    for (int i = 0; i < 4; ++i) {
      const char h = s_[p_++];
      v <<= 4;
      if (h >= '0' && h <= '9')
        v |= static_cast<unsigned>(h - '0');
      else if (h >= 'a' && h <= 'f')
        v |= static_cast<unsigned>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F')
        v |= static_cast<unsigned>(h - 'A' + 10);
      else
        syntax("bad \\u escape");
    }
    return v;
  }

  void escape(std::string& out) {
    ++p_;  // the backslash
    if (p_ >= s_.size()) syntax("unterminated string");
    const char e = s_[p_++];
    switch (e) {
      case '"':
      case '\\':
      case '/':
        out.push_back(e);
        return;
      case 'b':
        out.push_back('\b');
        return;
      case 'f':
        out.push_back('\f');
        return;
      case 'n':
        out.push_back('\n');
        return;
      case 'r':
        out.push_back('\r');
        return;
      case 't':
        out.push_back('\t');
        return;
      case 'u':
        break;
      default:
        syntax("bad escape");
    }
    unsigned cp = hex4();
    if (cp >= 0xDC00 && cp <= 0xDFFF) syntax("lone low surrogate");
    if (cp >= 0xD800 && cp <= 0xDBFF) {
      if (s_.substr(p_, 2) != "\\u") syntax("lone high surrogate");
      p_ += 2;
      const unsigned lo = hex4();
      if (lo < 0xDC00 || lo > 0xDFFF) syntax("lone high surrogate");
      cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
    }
    if (cp < 0x80) {
      out.push_back(static_cast<char>(cp));
    } else if (cp < 0x800) {
      out.push_back(static_cast<char>(0xC0 | (cp >> 6)));
      out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
      out.push_back(static_cast<char>(0xE0 | (cp >> 12)));
      out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      out.push_back(static_cast<char>(0xF0 | (cp >> 18)));
      out.push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    }
  }

  /// One multi-byte UTF-8 sequence, well formed (no overlong form, no
  /// surrogate, at most U+10FFFF), copied to `out`.
  void utf8(std::string& out) {
    const unsigned char c = static_cast<unsigned char>(s_[p_]);
    int more = 0;
    unsigned cp = 0, min = 0;
    if ((c & 0xE0) == 0xC0) {
      more = 1, cp = c & 0x1F, min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      more = 2, cp = c & 0x0F, min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      more = 3, cp = c & 0x07, min = 0x10000;
    } else {
      syntax("invalid UTF-8");
    }
    if (p_ + more >= s_.size()) syntax("invalid UTF-8");
    for (int i = 1; i <= more; ++i) {
      const unsigned char k = static_cast<unsigned char>(s_[p_ + i]);
      if ((k & 0xC0) != 0x80) syntax("invalid UTF-8");
      cp = (cp << 6) | (k & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) syntax("invalid UTF-8");
    out.append(s_.data() + p_, more + 1);
    p_ += more + 1;
  }

  std::string_view s_;
  std::size_t p_ = 0;
};

[[noreturn]] void breach(const std::string& what) { throw SchemaError{what}; }

/// JSON Schema's "integer": a number without fractional part, however
/// written (2.0 and 2e0 are integers too).
long long integer(const Cursor::Number& n, const std::string& name) {
  if (n.text.find_first_of(".eE") == std::string_view::npos) {
    long long v = 0;
    const auto r = std::from_chars(n.text.data(), n.text.data() + n.text.size(), v);
    if (r.ec == std::errc()) return v;
    breach(name + " is out of range");
  }
  if (std::floor(n.value) != n.value) breach(name + " is not an integer");
  if (std::abs(n.value) > 9.2e18) breach(name + " is out of range");
  return static_cast<long long>(n.value);
}

/// What the next value is, for a breach ("must be a number, not a string").
std::string type_of_next(Cursor& c) {
  switch (c.peek()) {
    case '{':
      return "an object";
    case '[':
      return "an array";
    case '"':
      return "a string";
    case 't':
    case 'f':
      return "a boolean";
    case 'n':
      return "null";
    default: {
      const char n = c.peek();
      return n == '-' || (n >= '0' && n <= '9') ? "a number" : "no JSON value";
    }
  }
}

void need(Cursor& c, char first, const std::string& name, const char* type) {
  const char n = c.peek();
  const bool ok = first == '0' ? (n == '-' || (n >= '0' && n <= '9')) : n == first;
  if (!ok) breach(name + " must be " + type + ", not " + type_of_next(c));
}

double number(Cursor& c, const std::string& name) {
  need(c, '0', name, "a number");
  return c.number().value;
}

std::string string(Cursor& c, const std::string& name) {
  need(c, '"', name, "a string");
  return c.string();
}

/// Reads an array's elements with `item(index)`, at most kMaxReplyItems.
template <class F>
void array(Cursor& c, const std::string& name, F&& item) {
  need(c, '[', name, "an array");
  c.expect('[');
  if (c.take(']')) return;
  for (std::size_t i = 0;; ++i) {
    if (i == kMaxReplyItems)
      breach(name + " has more than " + std::to_string(kMaxReplyItems) + " items");
    item(i);
    if (c.take(',')) continue;
    c.expect(']');
    return;
  }
}

/// Reads an object's members with `member(key)`, which reads the value or
/// returns false to have it skipped; `depth` is the object's own nesting
/// level (the reply's is 1).
template <class F>
void object(Cursor& c, const std::string& name, F&& member, int depth = 1) {
  need(c, '{', name, "an object");
  c.expect('{');
  if (c.take('}')) return;
  for (;;) {
    if (c.peek() != '"') c.syntax("member name expected");
    const std::string key = c.string();
    c.expect(':');
    if (!member(key)) c.skip(depth);
    if (c.take(',')) continue;
    c.expect('}');
    return;
  }
}

int saturated_int(long long v) {
  if (v > std::numeric_limits<int>::max()) return std::numeric_limits<int>::max();
  if (v < std::numeric_limits<int>::min()) return std::numeric_limits<int>::min();
  return static_cast<int>(v);
}

SourceLocation where(Cursor& c) {
  SourceLocation w;
  bool file = false, line = false, column = false;
  object(c, "where", [&](const std::string& key) {
    if (key == "file") {
      if (file) breach("where.file appears twice");
      w.file = string(c, "where.file");
      file = true;
    } else if (key == "line") {
      if (line) breach("where.line appears twice");
      need(c, '0', "where.line", "an integer");
      w.line = saturated_int(integer(c.number(), "where.line"));
      line = true;
    } else if (key == "column") {
      if (column) breach("where.column appears twice");
      need(c, '0', "where.column", "an integer");
      w.column = saturated_int(integer(c.number(), "where.column"));
      column = true;
    } else {
      breach("where has the member '" + key + "' the schema does not allow");
    }
    return true;
  });
  if (!file) breach("where lacks file");
  return w;
}

Status status(Cursor& c) {
  const std::string s = string(c, "status");
  if (s == "running") return Status::Running;
  if (s == "success") return Status::Success;
  if (s == "failure") return Status::Failure;
  if (s == "idle") return Status::Idle;
  breach("status '" + s + "' is none of running, success, failure, idle");
}

/// The members of every reply definition, each read as it comes. Which
/// definition applies (reply_error or the op's) is known only once the
/// whole object is read: `error` may come last. So the op's members are
/// read as the op's definition says and `where` as reply_error's, each
/// breach kept until the definition is known: a member the applying
/// definition does not name is unconstrained.
struct Members {
  bool version = false, id = false, time = false, backend = false, ops = false, limits = false,
       status = false, poses = false, stamps = false, facts = false, error = false, where = false;
  std::optional<std::string> op_breach;     // counts unless this is an error reply
  std::optional<std::string> where_breach;  // counts if it is one
};

}  // namespace

const char* reply_definition(ReplyKind kind) {
  switch (kind) {
    case ReplyKind::Hello:
      return "reply_hello";
    case ReplyKind::Time:
      return "reply_time";
    case ReplyKind::Observe:
      return "reply_observe";
    case ReplyKind::Status:
      return "reply_status";
    case ReplyKind::Facts:
      return "reply_facts";
  }
  return "reply";
}

Reply read_reply(std::string_view text, ReplyKind kind) {
  if (text.size() > kMaxReplyBytes)
    throw ProtocolError("a reply of " + std::to_string(text.size()) + " bytes is longer than " +
                        std::to_string(kMaxReplyBytes) + ": " + shown_start(text));
  Reply r;
  Members m;
  std::string def = reply_definition(kind);
  try {
    Cursor c(text);
    if (c.peek() != '{') throw SyntaxError{"not an object"};
    // Reads one member's value with `read`; a breach is noted in `slot`
    // (the first one counts) and the value stepped over from its start, so
    // its syntax is still checked.
    const auto deferred = [&](std::optional<std::string>& slot, auto&& read) {
      const std::size_t start = c.pos();
      try {
        read();
      } catch (const SchemaError& e) {
        if (!slot) slot = e.what;
        c.seek(start);
        c.skip(1);
      }
    };
    const auto once = [&](bool& seen, const std::string& key) {
      if (seen) breach("the member '" + key + "' appears twice");
      seen = true;
    };
    object(c, "the reply", [&](const std::string& key) {
      if (key == "ilbert_robot") {
        once(m.version, key);
        need(c, '0', key, "the number 1");
        if (c.number().value != 1.0) breach("ilbert_robot must be 1 (this client's version)");
      } else if (key == "id") {
        once(m.id, key);
        need(c, '0', key, "an integer");
        r.id = integer(c.number(), key);
        if (r.id < 0) breach("id must be at least 0");
      } else if (key == "error") {
        once(m.error, key);
        r.error = string(c, key);
      } else if (key == "where") {
        once(m.where, key);
        deferred(m.where_breach, [&] { r.where = where(c); });
      } else if (kind != ReplyKind::Facts && key == "time") {
        once(m.time, key);
        deferred(m.op_breach, [&] { r.time = number(c, key); });
      } else if (kind == ReplyKind::Hello && key == "backend") {
        once(m.backend, key);
        deferred(m.op_breach, [&] { r.backend = string(c, key); });
      } else if (kind == ReplyKind::Hello && key == "ops") {
        once(m.ops, key);
        deferred(m.op_breach, [&] {
          array(c, key, [&](std::size_t i) {
            r.ops.push_back(string(c, "ops[" + std::to_string(i) + "]"));
          });
        });
      } else if (kind == ReplyKind::Hello && key == "limits") {
        once(m.limits, key);
        deferred(m.op_breach, [&] {
          bool speed = false, acceleration = false, aperture = false;
          const auto limit = [&](bool& seen, double& value, const std::string& name) {
            const std::string full = "limits." + name;
            if (seen) breach("the member '" + full + "' appears twice");
            seen = true;
            value = number(c, full);
            if (value < 0) breach(full + " must be at least 0");
          };
          object(
              c, key,
              [&](const std::string& k) {
                if (k == "max_speed")
                  limit(speed, r.max_speed, k);
                else if (k == "max_acceleration")
                  limit(acceleration, r.max_acceleration, k);
                else if (k == "max_aperture_speed")
                  limit(aperture, r.max_aperture_speed, k);
                else
                  return false;  // a later limit: allowed, skipped
                return true;
              },
              2);
        });
      } else if (kind == ReplyKind::Status && key == "status") {
        once(m.status, key);
        deferred(m.op_breach, [&] { r.status = status(c); });
      } else if (kind == ReplyKind::Observe && key == "poses") {
        once(m.poses, key);
        deferred(m.op_breach, [&] {
          array(c, key, [&](std::size_t i) {
            const std::string item = "poses[" + std::to_string(i) + "]";
            if (c.literal("null")) {
              r.poses.emplace_back();
              return;
            }
            std::array<double, 7> p{};
            std::size_t n = 0;
            array(c, item, [&](std::size_t k) {
              if (k == 7) breach(item + " has more than 7 numbers");
              p[k] = number(c, item + "[" + std::to_string(k) + "]");
              n = k + 1;
            });
            if (n != 7) breach(item + " has " + std::to_string(n) + " numbers, not 7");
            r.poses.emplace_back(p);
          });
        });
      } else if (kind == ReplyKind::Observe && key == "stamps") {
        once(m.stamps, key);
        deferred(m.op_breach, [&] {
          array(c, key, [&](std::size_t i) {
            r.stamps.push_back(number(c, "stamps[" + std::to_string(i) + "]"));
          });
        });
      } else if (kind == ReplyKind::Facts && key == "facts") {
        once(m.facts, key);
        deferred(m.op_breach, [&] {
          array(c, key, [&](std::size_t i) {
            r.facts.push_back(string(c, "facts[" + std::to_string(i) + "]"));
          });
        });
      } else {
        return false;  // a member this reply does not name: allowed, skipped
      }
      return true;
    });
    if (!c.at_end()) c.syntax("text after the object");

    if (!m.version) breach("ilbert_robot is missing");
    if (!m.id) breach("id is missing");
    if (m.error) {
      def = "reply_error";
      if (m.where_breach) breach(*m.where_breach);
      return r;
    }
    r.where.reset();
    if (m.op_breach) breach(*m.op_breach);
    const auto required = [&](bool seen, const char* key) {
      if (!seen) breach(std::string(key) + " is missing");
    };
    switch (kind) {
      case ReplyKind::Hello:
        required(m.backend, "backend");
        required(m.time, "time");
        break;
      case ReplyKind::Time:
        required(m.time, "time");
        break;
      case ReplyKind::Observe:
        required(m.time, "time");
        required(m.poses, "poses");
        required(m.stamps, "stamps");
        break;
      case ReplyKind::Status:
        required(m.status, "status");
        required(m.time, "time");
        break;
      case ReplyKind::Facts:
        required(m.facts, "facts");
        break;
    }
    return r;
  } catch (const SyntaxError& e) {
    if (e.what.rfind("nests deeper", 0) == 0)
      throw ProtocolError(e.what + ": " + shown_start(text));
    if (e.what == "not an object") throw ProtocolError("not a JSON object: " + shown_start(text));
    throw ProtocolError("not a JSON object (" + e.what + "): " + shown_start(text));
  } catch (const SchemaError& e) {
    throw ProtocolError(def + " breaks the protocol schema: " + e.what);
  }
}

}  // namespace ilbert::net
