// A small XML reader for bt.xml (the subset BehaviorTree.CPP 4 writes and
// reads): elements, attributes, comments, the five predefined entities, with
// line and column of every element; nesting is bounded. Private to
// framework/src/bt.
#pragma once

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ilbert/error.hpp"

namespace ilbert::bt_detail {

/// Instance-name prefix of the root guards (execution.safety) in bt.xml.
inline constexpr std::string_view kGuardPrefix = "safety_";

// Every node type BehaviorTree.CPP 4.10 registers itself: Tree::WriteTreeToXML
// with add_builtin_models declares them in TreeNodesModel; none is a task action.
inline bool is_btcpp_builtin(const std::string& s) {
  static const char* names[] = {"AlwaysFailure",
                                "AlwaysSuccess",
                                "Script",
                                "SetBlackboard",
                                "Sleep",
                                "UnsetBlackboard",
                                "WasEntryUpdated",
                                "ScriptCondition",
                                "AsyncFallback",
                                "AsyncSequence",
                                "Fallback",
                                "IfThenElse",
                                "Parallel",
                                "ParallelAll",
                                "ReactiveFallback",
                                "ReactiveSequence",
                                "Sequence",
                                "SequenceWithMemory",
                                "Switch2",
                                "Switch3",
                                "Switch4",
                                "Switch5",
                                "Switch6",
                                "TryCatch",
                                "WhileDoElse",
                                "Delay",
                                "ForceFailure",
                                "ForceSuccess",
                                "Inverter",
                                "KeepRunningUntilFailure",
                                "LoopBool",
                                "LoopDouble",
                                "LoopInt",
                                "LoopString",
                                "Precondition",
                                "Repeat",
                                "RetryUntilSuccessful",
                                "RunOnce",
                                "SkipUnlessUpdated",
                                "Timeout",
                                "WaitValueUpdate",
                                "SubTree"};
  return std::any_of(std::begin(names), std::end(names), [&](const char* n) { return s == n; });
}

struct XmlElement {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attrs;
  std::vector<XmlElement> children;
  int line = 0, column = 0;

  const std::string* attr(const std::string& key) const {
    for (const auto& [k, v] : attrs)
      if (k == key) return &v;
    return nullptr;
  }
};

class XmlReader {
 public:
  XmlReader(std::string_view text, std::string file) : s_(text), file_(std::move(file)) {}

  XmlElement document() {
    skip_misc();
    if (pos_ >= s_.size() || s_[pos_] != '<') fail("expected the <root> element");
    XmlElement root = element();
    skip_misc();
    if (pos_ < s_.size()) fail("text after the root element");
    return root;
  }

  [[noreturn]] void fail(const std::string& msg) const { fail_at(line_, col_, msg); }
  [[noreturn]] void fail_at(int line, int col, const std::string& msg) const {
    throw InputError(SourceLocation{file_, line, col}, msg);
  }

 private:
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void advance(std::size_t n = 1) {
    for (std::size_t i = 0; i < n && pos_ < s_.size(); ++i, ++pos_) {
      if (s_[pos_] == '\n') {
        ++line_;
        col_ = 1;
      } else {
        ++col_;
      }
    }
  }
  bool starts(std::string_view p) const { return s_.substr(pos_, p.size()) == p; }
  void skip_ws() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) advance();
  }
  void skip_until(std::string_view end, const char* what) {
    const std::size_t at = s_.find(end, pos_);
    if (at == std::string_view::npos) fail(std::string("unterminated ") + what);
    advance(at + end.size() - pos_);
  }
  // Whitespace, comments, declarations and (ignored) text.
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (starts("<!--")) {
        skip_until("-->", "comment");
      } else if (starts("<?")) {
        skip_until("?>", "declaration");
      } else if (starts("<!")) {
        skip_until(">", "declaration");
      } else {
        return;
      }
    }
  }
  std::string name_token() {
    std::string n;
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == ':' ||
          c == '.') {
        n += c;
        advance();
      } else {
        break;
      }
    }
    if (n.empty()) fail("expected a name");
    return n;
  }
  std::string unescape(std::string_view v, int line, int col) const {
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] != '&') {
        out += v[i];
        continue;
      }
      const std::size_t semi = v.find(';', i);
      if (semi == std::string_view::npos) fail_at(line, col, "bad entity in attribute");
      const std::string_view e = v.substr(i + 1, semi - i - 1);
      if (e == "amp")
        out += '&';
      else if (e == "lt")
        out += '<';
      else if (e == "gt")
        out += '>';
      else if (e == "quot")
        out += '"';
      else if (e == "apos")
        out += '\'';
      else
        fail_at(line, col, "unknown entity &" + std::string(e) + ";");
      i = semi;
    }
    return out;
  }
  /// Deeper nesting is refused, not recursed into until the stack overflows.
  static constexpr int kMaxDepth = 256;

  XmlElement element() {
    XmlElement e;
    e.line = line_;
    e.column = col_;
    if (++depth_ > kMaxDepth)
      fail("elements nested deeper than " + std::to_string(kMaxDepth) + " levels");
    advance();  // '<'
    e.name = name_token();
    for (;;) {
      skip_ws();
      if (starts("/>")) {
        advance(2);
        --depth_;
        return e;
      }
      if (peek() == '>') {
        advance();
        break;
      }
      if (pos_ >= s_.size()) fail("unterminated element <" + e.name + ">");
      const int al = line_, ac = col_;
      std::string key = name_token();
      skip_ws();
      if (peek() != '=') fail("expected '=' after attribute " + key);
      advance();
      skip_ws();
      const char q = peek();
      if (q != '"' && q != '\'') fail("expected a quoted value for attribute " + key);
      advance();
      const std::size_t end = s_.find(q, pos_);
      if (end == std::string_view::npos) fail("unterminated value of attribute " + key);
      std::string value = unescape(s_.substr(pos_, end - pos_), al, ac);
      advance(end + 1 - pos_);
      for (const auto& [k, v] : e.attrs)
        if (k == key) fail_at(al, ac, "duplicate attribute " + key);
      e.attrs.emplace_back(std::move(key), std::move(value));
    }
    // Content: child elements and ignored text, up to the close tag.
    for (;;) {
      while (pos_ < s_.size() && s_[pos_] != '<') advance();
      if (pos_ >= s_.size()) fail_at(e.line, e.column, "element <" + e.name + "> is not closed");
      if (starts("<!--") || starts("<?")) {
        skip_misc();
        continue;
      }
      if (starts("</")) {
        advance(2);
        const int cl = line_, cc = col_;
        const std::string close = name_token();
        skip_ws();
        if (peek() != '>') fail("expected '>'");
        advance();
        if (close != e.name)
          fail_at(cl, cc,
                  "closing </" + close + "> does not match <" + e.name + "> of line " +
                      std::to_string(e.line));
        --depth_;
        return e;
      }
      e.children.push_back(element());
    }
  }

  std::string_view s_;
  std::string file_;
  std::size_t pos_ = 0;
  int line_ = 1, col_ = 1;
  int depth_ = 0;
};

inline double parse_number(const XmlElement& e, const std::string& key, const std::string& file) {
  const std::string* v = e.attr(key);
  if (!v) throw InputError(SourceLocation{file, e.line, e.column}, "<" + e.name + "> needs " + key);
  const char* begin = v->c_str();
  char* end = nullptr;
  const double d = std::strtod(begin, &end);
  if (v->empty() || end != begin + v->size())
    throw InputError(SourceLocation{file, e.line, e.column},
                     "attribute " + key + "=\"" + *v + "\" is not a number");
  return d;
}

}  // namespace ilbert::bt_detail
