// net_backend's typed reply reader (plugins/net_backend/reply_reader.hpp)
// against the protocol's contract, schemas/robot_protocol.schema.json: every
// `examples` entry of a reply definition is accepted by the reader and by
// the generic schema validator, every `x-counterexamples` entry refused by
// both. Then what the schema cannot say: the reader's syntax checks, its
// bounds on size, nesting and array length, and the values it reads.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ilbert/robot_protocol.hpp"
#include "net_backend/reply_reader.hpp"
#include "support/test_util.hpp"

using namespace ilbert;
using net::ReplyKind;
using json = nlohmann::json;

namespace {

const json& protocol_schema() {
  static const json schema =
      json::parse(test::read_text(test::source_dir() / "schemas/robot_protocol.schema.json"));
  return schema;
}

const std::vector<std::pair<std::string, ReplyKind>>& reply_kinds() {
  static const std::vector<std::pair<std::string, ReplyKind>> kinds = {
      {"reply_hello", ReplyKind::Hello},
      {"reply_time", ReplyKind::Time},
      {"reply_observe", ReplyKind::Observe},
      {"reply_status", ReplyKind::Status},
      {"reply_facts", ReplyKind::Facts}};
  return kinds;
}

bool reader_accepts(const std::string& text, ReplyKind kind) {
  try {
    net::read_reply(text, kind);
    return true;
  } catch (const net::ProtocolError&) {
    return false;
  }
}

bool schema_accepts(const std::string& text, const std::string& def) {
  try {
    net::check_text(text, {def});
    return true;
  } catch (const net::ProtocolError&) {
    return false;
  }
}

}  // namespace

TEST_CASE(
    "the reply reader accepts every example of the protocol schema and refuses every "
    "counter-example, as the schema does",
    "[protocol][reply_reader]") {
  const json& defs = protocol_schema()["definitions"];
  int examples = 0, counter = 0;
  for (const auto& [def, kind] : reply_kinds()) {
    REQUIRE(defs.contains(def));
    REQUIRE(defs[def]["examples"].size() >= 2);
    REQUIRE(defs[def]["x-counterexamples"].size() >= 3);
    REQUIRE(net::reply_definition(kind) == def);
    for (const auto& e : defs[def]["examples"]) {
      const std::string text = e.dump();
      INFO(def << " example " << text);
      CHECK(schema_accepts(text, def));
      CHECK(reader_accepts(text, kind));
      CHECK_FALSE(net::read_reply(text, kind).error.has_value());
      ++examples;
    }
    for (const auto& e : defs[def]["x-counterexamples"]) {
      const std::string text = e.dump();
      INFO(def << " counter-example " << text);
      CHECK_FALSE(schema_accepts(text, def));
      CHECK_FALSE(reader_accepts(text, kind));
      ++counter;
    }
  }
  // An error reply answers any request: each kind reads it as one.
  for (const auto& e : defs["reply_error"]["examples"]) {
    const std::string text = e.dump();
    INFO("reply_error example " << text);
    CHECK(schema_accepts(text, "reply_error"));
    for (const auto& [def, kind] : reply_kinds()) {
      CHECK(reader_accepts(text, kind));
      CHECK(net::read_reply(text, kind).error.value_or("") == e["error"].get<std::string>());
    }
    ++examples;
  }
  for (const auto& e : defs["reply_error"]["x-counterexamples"]) {
    const std::string text = e.dump();
    INFO("reply_error counter-example " << text);
    CHECK_FALSE(schema_accepts(text, "reply_error"));
    for (const auto& [def, kind] : reply_kinds()) CHECK_FALSE(reader_accepts(text, kind));
    ++counter;
  }
  CHECK(examples >= 15);
  CHECK(counter >= 30);
}

TEST_CASE("the reply reader reads the values it checks", "[protocol][reply_reader]") {
  const net::Reply o = net::read_reply(
      R"({"ilbert_robot": 1, "id": 12, "time": 0.5,
          "poses": [[0.42, -0.31, 5e-2, 0, 0, 0.6, 0.8], null], "stamps": [0.5, 0.25]})",
      ReplyKind::Observe);
  CHECK(o.id == 12);
  CHECK(o.time.value_or(-1) == 0.5);
  REQUIRE(o.poses.size() == 2);
  REQUIRE(o.poses[0].has_value());
  CHECK((*o.poses[0])[1] == -0.31);
  CHECK((*o.poses[0])[2] == 0.05);
  CHECK((*o.poses[0])[5] == 0.6);
  CHECK_FALSE(o.poses[1].has_value());
  CHECK(o.stamps == std::vector<double>{0.5, 0.25});

  const net::Reply s = net::read_reply(R"({"ilbert_robot":1,"id":2e0,"status":"success","time":3})",
                                       ReplyKind::Status);
  CHECK(s.id == 2);  // 2e0 is an integer to JSON Schema
  CHECK(s.status == Status::Success);

  const net::Reply f = net::read_reply(
      R"({"ilbert_robot":1,"id":3,"facts":["a\"b\\c\/d\n", "\u00e9\ud83e\udd16", "é"]})",
      ReplyKind::Facts);
  REQUIRE(f.facts.size() == 3);
  CHECK(f.facts[0] == "a\"b\\c/d\n");
  CHECK(f.facts[1] == "\xc3\xa9\xf0\x9f\xa4\x96");
  CHECK(f.facts[2] == "\xc3\xa9");

  const net::Reply e = net::read_reply(
      R"({"ilbert_robot":1,"id":4,"error":"bad param","where":{"file":"p.yaml","line":3,"column":9}})",
      ReplyKind::Hello);
  REQUIRE(e.error.has_value());
  CHECK(*e.error == "bad param");
  REQUIRE(e.where.has_value());
  CHECK(e.where->file == "p.yaml");
  CHECK(e.where->line == 3);
  CHECK(e.where->column == 9);

  // A member the definition does not name is stepped over, whatever it holds.
  const net::Reply t = net::read_reply(
      R"({"extra": {"a": [1, 2.5, "x]}", true, false, null, {}], "b": {}}, "ilbert_robot": 1,
          "id": 7, "time": 1})",
      ReplyKind::Time);
  CHECK(t.id == 7);
  CHECK(t.time.value_or(-1) == 1.0);
}

TEST_CASE("the reply reader refuses text that is not one JSON object, saying so",
          "[protocol][reply_reader]") {
  const std::string ok = R"({"ilbert_robot":1,"id":1,"time":0})";
  REQUIRE(reader_accepts(ok, ReplyKind::Time));
  for (const std::string bad :
       {std::string(""),
        std::string("garbage"),
        std::string("[1]"),
        std::string("\x01\x02"),
        ok + "x",
        ok + "{}",
        ok.substr(0, ok.size() - 1),
        std::string(R"({"ilbert_robot":1,})"),
        std::string(R"({"ilbert_robot":1 "id":1,"time":0})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":01})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":.5})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":1.})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":1e})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":+1})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":NaN})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":1e999})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":0,"x":tru})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":0,"x":[1,]})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":0,"x":{"a"}})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":0,"x":"\q"})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":0,"x":"\ud83e"})"),
        std::string(R"({"ilbert_robot":1,"id":1,"time":0,"x":"\udd16"})"),
        std::string("{\"ilbert_robot\":1,\"id\":1,\"time\":0,\"x\":\"tab\there\"}"),
        std::string("{\"ilbert_robot\":1,\"id\":1,\"time\":0,\"x\":\"\xff\"}"),
        std::string("{\"ilbert_robot\":1,\"id\":1,\"time\":0,\"x\":\"\xc0\xaf\"}"),
        std::string("{\"ilbert_robot\":1,\"id\":1,\"time\":0,\"x\":\"\xed\xa0\x80\"}"),
        std::string("{\"ilbert_robot\":1,\"id\":1,\"time\":0,\"x\":\"\xe2\x82\"}")}) {
    INFO(bad);
    try {
      net::read_reply(bad, ReplyKind::Time);
      FAIL("accepted");
    } catch (const net::ProtocolError& e) {
      CHECK(std::string(e.what()).find("not a JSON object") != std::string::npos);
    }
  }
  // A breach of the syntax after one of the schema is still the syntax's.
  CHECK_THROWS_AS(net::read_reply(R"({"ilbert_robot":1,"id":1,"time":"0","x":[})", ReplyKind::Time),
                  net::ProtocolError);
}

TEST_CASE(
    "the reply reader enforces its bounds while it reads: nesting, size, items, "
    "duplicates",
    "[protocol][reply_reader]") {
  const auto what = [](const std::string& text, ReplyKind kind = ReplyKind::Time) {
    try {
      net::read_reply(text, kind);
    } catch (const net::ProtocolError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string head = R"({"ilbert_robot":1,"id":1,"time":0,"x":)";
  // 64 levels with the reply's own object are fine, 65 are not; nothing
  // recurses, so 100,000 levels cost what their text costs.
  CHECK(what(head + std::string(63, '[') + std::string(63, ']') + "}") == "accepted");
  CHECK(
      what(head + std::string(64, '[') + std::string(64, ']') + "}").find("nests deeper than 64") !=
      std::string::npos);
  CHECK(what(head + std::string(100000, '[') + std::string(100000, ']') + "}")
            .find("nests deeper than 64") != std::string::npos);
  std::string objects = head;
  for (int i = 0; i < 64; ++i) objects += "{\"a\":";
  objects += "1" + std::string(64, '}') + "}";
  CHECK(what(objects).find("nests deeper than 64") != std::string::npos);
  // Inside a member the reader types: a pose of arrays is refused, its
  // depth counted all the same.
  CHECK(what(R"({"ilbert_robot":1,"id":1,"time":0,"stamps":[],"poses":[)" +
                 std::string(100000, '[') + std::string(100000, ']') + "]}",
             ReplyKind::Observe)
            .find("nests deeper than 64") != std::string::npos);

  // Size: refused before a byte is read.
  const std::string big = head + "\"" + std::string(net::kMaxReplyBytes, 'a') + "\"}";
  CHECK(what(big).find("longer than") != std::string::npos);

  // Items per array.
  std::string facts = R"({"ilbert_robot":1,"id":1,"facts":[)";
  for (std::size_t i = 0; i <= net::kMaxReplyItems; ++i) facts += i ? ",\"\"" : "\"\"";
  facts += "]}";
  CHECK(what(facts, ReplyKind::Facts).find("more than") != std::string::npos);

  // A member twice: which one counts would be a guess.
  CHECK(what(R"({"ilbert_robot":1,"id":1,"time":0,"time":5})").find("twice") != std::string::npos);
  CHECK(what(R"({"ilbert_robot":1,"id":1,"id":2,"time":0})").find("twice") != std::string::npos);
  // Which definition a breach is reported against.
  CHECK(what(R"({"ilbert_robot":1,"id":1,"time":"0"})")
            .find("reply_time breaks the protocol schema") != std::string::npos);
  CHECK(what(R"({"ilbert_robot":1,"id":1,"error":"x","where":{"file":1}})")
            .find("reply_error breaks the protocol schema") != std::string::npos);
}
