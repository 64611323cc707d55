// A user who can be wrong (docs/refinement.md): the simulated teacher sees
// only what a person at the table sees, draws a per-participant error model
// from its seed, and the refinement engine copes with its info requests, late
// answers, slips it takes back, and answers that contradict earlier ones.
#include <catch2/catch.hpp>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "ilbert/refinement.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"
#include "tabletop_common/sim_backend.hpp"

using namespace ilbert;
namespace fs = std::filesystem;

namespace {

// The teacher's context has no way to reach the backend (its primitives'
// goals are the robot's internals).
template <class T>
constexpr bool reaches_backend = requires(T t) {
  t.backend;
};
static_assert(!reaches_backend<TeacherContext>);

/// The trash pipeline with `teacher` lines added to its teacher's params and
/// `scenario` (YAML list items) added to its scenarios.
struct Variant {
  test::TempDir dir{"user-errors"};
  std::unique_ptr<PluginRegistry> registry = PluginRegistry::discover();
  NoProgress quiet;
  std::unique_ptr<Session> session;

  explicit Variant(const std::string& teacher, const std::string& scenario = "",
                   bool earlier_learner = false) {
    std::ifstream in(earlier_learner ? test::trash_pipeline_earlier_learner()
                                     : test::source_dir() / "pipelines/trash_disposal.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    auto replace = [&](const std::string& what, const std::string& with) {
      REQUIRE(yaml.find(what) != std::string::npos);
      yaml.replace(yaml.find(what), what.size(), with);
    };
    if (!earlier_learner)
      replace("world: worlds/",
              "world: " + (test::source_dir() / "pipelines/worlds").string() + "/");
    replace("      expert:\n", teacher + "      expert:\n");
    replace("\nscenarios:\n", "\nscenarios:\n" + scenario);
    test::write_text(dir / "trash.yaml", yaml);
    session = std::make_unique<Session>(load_pipeline(dir / "trash.yaml", registry.get()),
                                        *registry, quiet);
  }

  /// Learns from one careful participant (seed) into dir/model.
  void learn(std::uint64_t seed) {
    DemoRequest req;
    req.out_dir = dir / "recordings";
    req.demos_per_participant = 3;
    req.seed = seed;
    save_model(session->learn(session->prepare_all(session->make_demos(req))), dir / "model");
  }

  RefinementReport refine(const std::string& scenario, std::uint64_t seed) {
    ModelStore store = ModelStore::open(dir / "model", session->pipeline());
    auto teacher = session->make_teacher("", scenario, seed);
    Refiner refiner(*session, store, *teacher);
    ExecuteOptions eo;
    eo.scenario = scenario;
    eo.seed = seed;
    return refiner.execute(eo);
  }
};

/// Move-to-Trash stops 32 cm above the trash: a person sees it did not get
/// there ("did it succeed?" no), a wrong "yes" is a slip.
const std::string kFarAbove =
    "  - name: far_above\n"
    "    description: Move-to-Trash stops 32 cm above the trash.\n"
    "    backend:\n"
    "      action_overrides:\n"
    "        move_to_trash: {offset: [0.0, 0.0, 0.32]}\n";

/// Move-to-Trash stops 22 cm above the trash (17 cm above its top): farther
/// than "right above", inside what the demonstrations' conditions admit.
const std::string kHighAbove =
    "  - name: high_above\n"
    "    description: Move-to-Trash stops 22 cm above the trash.\n"
    "    backend:\n"
    "      action_overrides:\n"
    "        move_to_trash: {offset: [0.0, 0.0, 0.22]}\n";

std::vector<std::pair<std::string, std::string>> dialogue_of(const RefinementReport& r) {
  std::vector<std::pair<std::string, std::string>> d;
  for (const auto& rec : r.records) d.insert(d.end(), rec.dialogue.begin(), rec.dialogue.end());
  d.insert(d.end(), r.unresolved.begin(), r.unresolved.end());
  return d;
}

}  // namespace

TEST_CASE("the teacher's inputs: poses and facts from poses, the same whatever the robot's goals",
          "[teacher]") {
  const Pipeline pipeline =
      load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", nullptr);
  const auto model = tabletop::SceneModel::from_world(World::load(pipeline.world));
  // B's robot would end every move elsewhere: its primitives' goals differ.
  tabletop::SimTabletop a, b;
  a.configure_with(YAML::Load("{}"), model, SourceLocation{pipeline.file.string(), 1, 1});
  b.configure_with(YAML::Load("{action_overrides: {move_to_trash: {offset: [0, 0, 0.16]}, "
                              "move_to_trashcan: {offset: [0.05, 0, 0.47]}, "
                              "move_to_lid: {offset: [0, 0, 0.2]}, "
                              "move_to_drop_off: {offset: [0, 0.1, 0.3]}}}"),
                   model, SourceLocation{pipeline.file.string(), 1, 1});
  a.bind_actions(pipeline.actions);
  b.bind_actions(pipeline.actions);
  test::TrashSession rig;
  auto teacher = rig.session.make_teacher("", "");
  int compared = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    a.reset(seed);
    b.reset(seed);
    // The hand where each of A's moves ends, and on the way there.
    for (const auto& p : a.primitives()) {
      if (p.kind != tabletop::PrimitiveKind::MoveTo) continue;
      for (double s : {0.5, 1.0}) {
        const Eigen::Vector3d at =
            s * p.goal(a.scene()) + (1 - s) * a.scene().model().gripper().home;
        a.scene().set_tcp(at);
        b.scene().set_tcp(at);
        INFO("seed " << seed << ", " << s << " of the way to " << p.action << "'s goal");
        const auto fa = a.facts(), fb = b.facts();
        CHECK(fa == fb);
        for (const auto& f : fa) CHECK(f.rfind("at:", 0) != 0);  // no robot goal enters
        TeacherContext ca, cb;
        ca.view.poses = a.observe(pipeline.entity_names());
        ca.view.facts = fa;
        cb.view.poses = b.observe(pipeline.entity_names());
        cb.view.facts = fb;
        Question q;
        q.kind = Question::Kind::ChooseAction;
        for (const auto& act : pipeline.actions) q.options.push_back(act.name);
        CHECK(teacher->ask(q, ca).action == teacher->ask(q, cb).action);
        ++compared;
      }
    }
    // At the end of A's Move-to-Trash the person sees the hand at the trash.
    a.scene().set_tcp(a.primitives()[pipeline.action_index("move_to_trash")].goal(a.scene()));
    const auto seen = a.facts();
    CHECK(std::find(seen.begin(), seen.end(), "near:hand:trash") != seen.end());
    TeacherContext ctx;
    ctx.view.facts = seen;
    Question q;
    q.kind = Question::Kind::ActionSucceeded;
    q.action = "move_to_trash";
    CHECK(teacher->ask(q, ctx).yes);
    // 16 cm above it (B's pre-grasp pose) the hand is right above, not at it.
    b.scene().set_tcp(b.primitives()[pipeline.action_index("move_to_trash")].goal(b.scene()));
    const auto above = b.facts();
    CHECK(std::find(above.begin(), above.end(), "near:hand:trash") == above.end());
    CHECK(std::find(above.begin(), above.end(), "above:hand:trash") != above.end());
  }
  CHECK(compared == 24);
}

TEST_CASE("each participant draws their own error rates from the seed, reproducibly", "[teacher]") {
  Variant v("      wrong_success_rate: [0.0, 1.0]\n      late_rate: 1.0\n      late_s: [3, 3]\n");
  // The user sees nothing done yet: Move-to-Trash must run; "yes, it
  // succeeded" is the wrong answer.
  TeacherContext ctx;
  Question q;
  q.kind = Question::Kind::ActionSucceeded;
  q.action = "move_to_trash";
  auto wrong_yes = [&](std::uint64_t seed) {
    auto teacher = v.session->make_teacher("", "", seed);
    std::vector<bool> said;
    for (int i = 0; i < 60; ++i) {
      const Answer a = teacher->ask(q, ctx);
      CHECK(a.delay_s == 3.0);  // every answer late, by 3 s
      said.push_back(a.yes);
    }
    return said;
  };
  std::set<long> counts;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const auto said = wrong_yes(seed);
    CHECK(said == wrong_yes(seed));  // the same participant again
    counts.insert(std::count(said.begin(), said.end(), true));
  }
  CHECK(counts.size() >= 5);  // participants differ

  // A careful participant (rates 0) never slips; one who always asks for
  // info asks first, then answers.
  Variant careful("      info_rate: 1.0\n");
  auto teacher = careful.session->make_teacher("", "", 4);
  const Answer first = teacher->ask(q, ctx);
  CHECK(first.wants_info);
  q.infos = {"Move the open gripper to the trash, fingers around it."};
  const Answer then = teacher->ask(q, ctx);
  CHECK_FALSE(then.wants_info);
  CHECK_FALSE(then.yes);

  Variant bad("      late_s: [5, 1]\n");
  CHECK_THROWS_WITH(bad.session->make_teacher("", "", 1), Catch::Contains("late_s"));
}

TEST_CASE("the engine answers an info request and waits for a late answer", "[refinement]") {
  Variant v("      info_rate: 1.0\n      late_rate: 1.0\n      late_s: [2, 2]\n");
  v.learn(1);
  const RefinementReport r = v.refine("trash_outside_area", 1);
  CHECK(r.execution.success);
  CHECK(r.info_requests > 0);
  const auto d = dialogue_of(r);
  int answers = 0;
  bool shown = false;
  for (size_t i = 0; i < d.size(); ++i) {
    if (d[i].second.rfind("(what does", 0) == 0) {
      REQUIRE(i + 1 < d.size());
      // Asked again with the action's info line.
      shown =
          shown || d[i + 1].first.find("Move the open gripper to the trash") != std::string::npos;
    } else {
      ++answers;
    }
  }
  CHECK(shown);
  // Every real answer took 2 s, which the robot waited.
  CHECK(r.waited_s == Approx(2.0 * answers));
  CHECK(r.execution.ticks > 0);
}

TEST_CASE("a slip the simulated user notices at the next question is taken back", "[refinement]") {
  // The confused user of §4.3.3 says "no" to Move-to-Trash (a slip), notices
  // at the next question, takes it back and answers with care from then on.
  Variant v("      confusion_rate: 1.0\n      notice_rate: 1.0\n");
  v.learn(1);
  const RefinementReport r = v.refine("trash_outside_area", 1);
  CHECK(r.execution.success);
  CHECK(r.undone >= 1);
  // The dialogue started over, in no record.
  const auto& back = r.taken_back;
  REQUIRE(back.size() == 2);
  CHECK(back[0].first.find("Is move_to_trash the right next step?") != std::string::npos);
  CHECK(back[0].second == "no");  // the slip
  CHECK(back[1].second == "(my previous answer was wrong: undo it)");
  // Asked anew, the right answer, and no change for the slip.
  const auto d = dialogue_of(r);
  REQUIRE_FALSE(d.empty());
  CHECK(d[0].first == back[0].first);
  CHECK(d[0].second == "yes");
  // ... so the run changes the model as the careful user's run does.
  Variant careful("");
  careful.learn(1);
  const RefinementReport plain = careful.refine("trash_outside_area", 1);
  auto changes = [](const RefinementReport& rep) {
    std::vector<std::string> out;
    for (const auto& rec : rep.records)
      for (const auto& c : rec.changes) out.push_back(c.action + " " + c.side + " " + c.feature);
    return out;
  };
  CHECK(changes(r) == changes(plain));
}

namespace {
/// A person who, at the first question after `after` answers, says their
/// previous answer was wrong; otherwise the simulated user.
class TakesBack : public Teacher {
 public:
  TakesBack(PluginPtr<Teacher> inner, int after) : inner_(std::move(inner)), after_(after) {}
  Answer ask(const Question& q, const TeacherContext& ctx) override {
    if (asked_++ == after_) {
      Answer a;
      a.undo_previous = true;
      return a;
    }
    return inner_->ask(q, ctx);
  }

 private:
  PluginPtr<Teacher> inner_;
  int after_, asked_ = 0;
};
}  // namespace

TEST_CASE("taking back an answer whose change is committed undoes that change", "[refinement]") {
  // The earlier learner settings' tree asks on trash_outside_area
  // (support/trash_session.hpp).
  Variant v("", "", true);
  v.learn(1);
  // The careful user's run: which answer committed the first change?
  const RefinementReport plain = v.refine("trash_outside_area", 1);
  REQUIRE(plain.records.size() >= 2);
  const int first_dialogue = static_cast<int>(plain.records.front().dialogue.size());
  REQUIRE(first_dialogue > 0);
  Variant w("", "", true);
  w.learn(1);
  ModelStore store = ModelStore::open(w.dir / "model", w.session->pipeline());
  // Right after the first dialogue: "my previous answer was wrong".
  TakesBack teacher(w.session->make_teacher("", "trash_outside_area", 1), first_dialogue);
  Refiner refiner(*w.session, store, teacher);
  ExecuteOptions eo;
  eo.scenario = "trash_outside_area";
  eo.seed = 1;
  const RefinementReport r = refiner.execute(eo);
  REQUIRE(r.records.size() >= 2);
  const RefinementRecord& first = r.records[0];
  CHECK(first.resolution == plain.records.front().resolution);
  auto undo = std::find_if(r.records.begin(), r.records.end(), [&](const RefinementRecord& rec) {
    return rec.failure == "undo" && rec.undoes == first.revision;
  });
  REQUIRE(undo != r.records.end());
  CHECK(r.undone == 1);
  // Its ranges went back; the dialogue then began anew and the run went on.
  for (const auto& c : first.changes) {
    bool reverted = false;
    for (const auto& u : undo->changes)
      reverted = reverted || (u.feature == c.feature && u.action == c.action &&
                              u.after == c.before && u.side == c.side);
    CHECK(reverted);
  }
  CHECK(r.execution.success);
}

namespace {
/// The contradiction question of `r`'s dialogue and the answer after it.
struct Asked {
  std::string question, answer, then_question, then_answer;
};
std::optional<Asked> contradiction_in(const RefinementReport& r) {
  const auto d = dialogue_of(r);
  for (size_t i = 0; i < d.size(); ++i)
    if (d[i].first.find("Does your new answer stand?") != std::string::npos) {
      Asked a{d[i].first, d[i].second, "", ""};
      if (i + 1 < d.size()) a.then_question = d[i + 1].first, a.then_answer = d[i + 1].second;
      return a;
    }
  return std::nullopt;
}
}  // namespace

TEST_CASE("an answer contradicting an earlier one is asked about; the earlier one can stand",
          "[refinement]") {
  // Move-to-Trash, confirmed as what must run while the hand was on its way,
  // then "succeeded" (a slip) where the model cannot tell the two apart.
  Variant v("      wrong_success_rate: 1.0\n", kFarAbove);
  v.learn(2);
  const RefinementReport r = v.refine("far_above", 2);
  CHECK(r.contradictions >= 1);
  const auto c = contradiction_in(r);
  REQUIRE(c);
  // It names both answers.
  CHECK(c->question.find("Which action should I perform now?\": move_to_trash") !=
        std::string::npos);
  CHECK(c->question.find("Did move_to_trash succeed?\": yes") != std::string::npos);
  // The simulated user, looking again, keeps the earlier answer: the new one
  // is withdrawn and the question asked again, answered right this time.
  CHECK(c->answer == "no");
  CHECK(c->then_question.find("Did move_to_trash succeed?") != std::string::npos);
  CHECK(c->then_answer == "no");
  for (const auto& rec : r.records) CHECK(rec.failure != "undo");  // the earlier change stands
}

namespace {
/// A person who says their new answer stands whenever asked about a
/// contradiction; otherwise the simulated user.
class NewStands : public Teacher {
 public:
  explicit NewStands(PluginPtr<Teacher> inner) : inner_(std::move(inner)) {}
  Answer ask(const Question& q, const TeacherContext& ctx) override {
    if (q.kind != Question::Kind::Contradiction) return inner_->ask(q, ctx);
    Answer a;
    a.yes = true;
    return a;
  }

 private:
  PluginPtr<Teacher> inner_;
};
}  // namespace

TEST_CASE("when the new answer stands the earlier one's change is undone", "[refinement]") {
  Variant v("      wrong_success_rate: 1.0\n", kFarAbove);
  v.learn(2);
  ModelStore store = ModelStore::open(v.dir / "model", v.session->pipeline());
  NewStands teacher(v.session->make_teacher("", "far_above", 2));
  Refiner refiner(*v.session, store, teacher);
  ExecuteOptions eo;
  eo.scenario = "far_above";
  eo.seed = 2;
  const RefinementReport r = refiner.execute(eo);
  const auto c = contradiction_in(r);
  REQUIRE(c);
  CHECK(c->answer == "yes");
  // The earlier answer's change (the first dialogue's) is undone, the new
  // answer ("it succeeded") adapts the post-condition.
  REQUIRE(r.records.size() >= 3);
  const long earlier = r.records.front().revision;
  auto undo = std::find_if(r.records.begin(), r.records.end(), [&](const RefinementRecord& rec) {
    return rec.failure == "undo" && rec.undoes == earlier;
  });
  REQUIRE(undo != r.records.end());
  CHECK(r.undone >= 1);
  auto after = undo + 1;
  REQUIRE(after != r.records.end());
  CHECK(after->resolution == "adapt_post");
}

TEST_CASE("the simulated user notices a slip only when the scene shows it", "[refinement]") {
  // The confused user of §4.3.3 (move_to_trash and move_to_trashcan mixed
  // up) who notices every slip they can see.
  auto registry = PluginRegistry::discover();
  NoProgress quiet;
  Session session(
      load_pipeline(test::source_dir() / "pipelines/trash_disposal.yaml", registry.get()),
      *registry, quiet);
  const YAML::Node users = YAML::Load("{confusion_rate: 1.0, notice_rate: 1.0}");
  Question slip;
  slip.kind = Question::Kind::ConfirmNextAction;
  slip.action = "move_to_trash";
  slip.text = "Is move_to_trash the right next step?";
  Question next;
  next.kind = Question::Kind::ConfirmNextAction;
  next.action = "move_to_trashcan";
  next.text = "Is move_to_trashcan the right next step?";
  TeacherContext start;  // nothing held: Move-to-Trash is the right step
  TeacherContext carrying;
  carrying.view.facts = {"held:trash"};  // moved on: Move-to-Trashcan is
  {
    auto user = session.make_teacher("", "", 1, users);
    CHECK_FALSE(user->ask(slip, start).yes);  // the slip: "no"
    // The robot is where it was: what the slip did is plain to see.
    CHECK(user->ask(next, start).undo_previous);
  }
  {
    auto user = session.make_teacher("", "", 1, users);
    CHECK_FALSE(user->ask(slip, start).yes);
    // The scene moved on past the step they slipped on: nothing to see.
    CHECK_FALSE(user->ask(next, carrying).undo_previous);
  }
}
