// The words the web pages show a person (framework/web/words.hpp,
// docs/web.md): the pipeline's `says:` and `label:`, the phrases made where
// they are absent, values in centimetres with at most three significant
// digits, the simulator's facts and the history's records as sentences.
#include <catch2/catch.hpp>
#include <regex>

#include "ilbert/error.hpp"
#include "ilbert/pipeline.hpp"
#include "support/test_util.hpp"
#include "words.hpp"

using namespace ilbert;
using ilbert::web::Words;

namespace {

const char* kSmall = R"(ilbert: 1
task: t
entities:
  objects: [cube, drop_zone]
  hand: [hand.wrist, hand.thumb, hand.index]
features:
  - {name: dis_hand_cube, kind: distance, of: [hand.wrist, cube]}
  - {name: dz, kind: distance_z, of: [cube, drop_zone], says: "how high the cube is over the zone"}
  - {name: speed, kind: velocity, of: [cube]}
actions:
  - {name: reach_cube, primitive: move_to, label: "Reach for the cube"}
  - {name: lift_cube, primitive: move_to}
stages:
  segmenter: {plugin: ground_truth_labels}
)";

/// Identifiers of the pipeline and numbers of more than three significant
/// digits: what no sentence for a person may contain.
void check_plain(const std::string& text, const Pipeline& p) {
  INFO(text);
  for (const auto& f : p.features) CHECK(text.find(f.name) == std::string::npos);
  for (const auto& a : p.actions) CHECK(text.find(a.name) == std::string::npos);
  static const std::regex number("[0-9]+(\\.[0-9]+)?");
  for (std::sregex_iterator it(text.begin(), text.end(), number), end; it != end; ++it) {
    std::string digits;
    for (char c : it->str())
      if (c != '.') digits += c;
    digits.erase(0, digits.find_first_not_of('0'));
    CHECK(digits.size() <= 3);
  }
}

}  // namespace

TEST_CASE("words: says and label from the pipeline, phrases from kind and entities", "[web]") {
  test::TempDir dir("words");
  test::write_text(dir / "p.yaml", kSmall);
  const Pipeline p = load_pipeline(dir / "p.yaml", nullptr);
  const Words w(p);
  CHECK(w.feature("dz") == "how high the cube is over the zone");
  CHECK(w.feature("dis_hand_cube") == "how far the hand is from the cube");
  CHECK(w.feature("speed") == "how fast the cube moves");
  CHECK(w.action("reach_cube") == "Reach for the cube");
  CHECK(w.action("lift_cube") == "Lift cube");
  CHECK(w.value("dis_hand_cube", 0.9431) == "94.3 cm");
  CHECK(w.value("dis_hand_cube", 1.2345) == "123 cm");
  CHECK(w.value("speed", 0.05) == "5 cm/s");
  CHECK(w.range("dz", Range{0.465, 0.48}) == "46.5 to 48 cm");
  CHECK(w.range("dz", Range{-std::numeric_limits<double>::infinity(), 0.1}) == "up to 10 cm");
  CHECK(web::short_number(12345.6) == "12300");
  CHECK(web::short_number(-0.01) == "0");
}

TEST_CASE("words: a misspelt description key is still an error", "[web][pipeline]") {
  test::TempDir dir("words");
  std::string text = kSmall;
  text.replace(text.find("says:"), 5, "sayz:");
  test::write_text(dir / "p.yaml", text);
  CHECK_THROWS_AS(load_pipeline(dir / "p.yaml", nullptr), InputErrors);
}

TEST_CASE("words: the trash pipeline's questions, facts and history speak without identifiers",
          "[web]") {
  const Pipeline p = load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", nullptr);
  const Words w(p);
  for (const auto& f : p.features) CHECK(!f.says.empty());
  for (const auto& a : p.actions) CHECK(!a.label.empty());

  Question q;
  q.kind = Question::Kind::ConfirmNextAction;
  q.action = "move_to_trash";
  q.failed_feature = "dis_xy_trashcan_lid";
  q.text = "I am trying to move_to_trash next, but dis_xy_trashcan_lid = 0 is outside";
  for (const auto& f : p.features) q.feature_names.push_back(f.name);
  q.feature_values.assign(q.feature_names.size(), 0.123456);
  const auto j = w.question(q, {{"dis_xy_trashcan_lid", Range{0.943, 0.958}}}, "");
  const std::string text = j["text"].get<std::string>() + " " + j["ask"].get<std::string>();
  check_plain(text, p);
  CHECK_THAT(
      text, Catch::Contains("how far the lid is from the can, sideways", Catch::CaseSensitive::No));
  CHECK_THAT(text, Catch::Contains("94.3 to 95.8 cm"));
  CHECK_THAT(text, Catch::Contains("Move to the trash"));

  // "Which action?" after a No: what was said, and every action of the task.
  Question choose;
  choose.kind = Question::Kind::ChooseAction;
  choose.options = {"move_to_trash", "grasp_trash", "move_to_trashcan", "release_trash"};
  const auto said = w.answered(q, false, "");
  const auto c = w.question(choose, {}, said);
  check_plain(c["text"].get<std::string>(), p);
  CHECK_THAT(c["text"].get<std::string>(), Catch::Contains("not the right next step"));
  REQUIRE(c["options"].size() == p.actions.size());
  bool lid_offered = false;
  for (const auto& o : c["options"])
    if (o["name"] == "move_to_lid") lid_offered = !o["learned"].get<bool>();
  CHECK(lid_offered);

  const auto facts = w.facts({"held:lid", "open", "over:lid:trashcan", "above:lid:trashcan",
                              "clear_over:lid:trashcan", "on:trash:table", "near:hand:lid",
                              "over:lid:trashcan_floor"});
  std::string all;
  for (const auto& f : facts) all += f + "; ";
  check_plain(all, p);
  CHECK(facts.size() == 5);
  CHECK_THAT(all, Catch::Contains("the hand holds the lid"));
  CHECK_THAT(all, Catch::Contains("the lid is right over the trashcan"));

  const nlohmann::json record{{"revision", 3},
                              {"failure", "post_condition"},
                              {"action", "move_to_trash"},
                              {"resolution", "adapt_post"},
                              {"changes",
                               {{{"action", "move_to_trash"},
                                 {"side", "post"},
                                 {"feature", "dis_hand_lid"},
                                 {"old", {0.4651, 0.4802}},
                                 {"new", {0.4651, 0.5612}}}}},
                              {"added_actions", {{{"name", "move_to_lid"}}}}};
  const auto h = w.history(record);
  std::string lines = h["title"].get<std::string>();
  for (const auto& l : h["lines"]) lines += " " + l.get<std::string>();
  check_plain(lines, p);
  CHECK_THAT(lines, Catch::Contains("46.5 to 56.1 cm (was 46.5 to 48 cm)"));
  CHECK_THAT(lines, Catch::Contains("New steps: Move to the lid"));
}
