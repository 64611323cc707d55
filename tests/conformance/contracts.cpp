// The contract every plugin of a kind must meet. Each TEST_CASE is tagged with
// its kind; the kit runs the ones of the plugin under test.
#include <catch2/catch.hpp>
#include <fstream>
#include <set>
#include <sstream>

#include "ilbert/features.hpp"
#include "ilbert/files.hpp"
#include "ilbert/motions.hpp"
#include "ilbert/session.hpp"
#include "ilbert/teacher.hpp"
#include "kit.hpp"

namespace ilbert::conformance {
namespace {

namespace fs = std::filesystem;

/// Recordings to test with: the pipeline's own demo source when it has one,
/// else nothing (the caller skips).
std::vector<fs::path> fixture_recordings() {
  auto& c = config();
  static std::vector<fs::path> cached;
  if (!cached.empty()) return cached;
  if (!c.loaded->stage("demos")) return {};
  NoProgress quiet;
  Session s(*c.loaded, *c.registry, quiet);
  DemoRequest req;
  req.out_dir = temp_dir("demos");
  req.participants = 1;
  req.demos_per_participant = c.loaded->demos_per_participant;
  req.seed = 7;
  cached = s.make_demos(req);
  return cached;
}

std::vector<Demonstration> fixture_demos() {
  auto& c = config();
  NoProgress quiet;
  Session s(*c.loaded, *c.registry, quiet);
  return s.prepare_all(fixture_recordings());
}

void check_segmentation(const Segmentation& segs, int frames) {
  int last = -1;
  for (const auto& s : segs) {
    INFO("segment " << s.action << " " << s.first << ".." << s.last);
    CHECK(!s.action.empty());
    CHECK(s.first > last);  // ordered, non-overlapping
    CHECK(s.first <= s.last);
    CHECK(s.first >= 0);
    CHECK(s.last < frames);
    last = s.last;
  }
}

std::string file_bytes(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec) ? read_file(p) : std::string();
}

}  // namespace

TEST_CASE("an extractor returns one pose per entity per frame", "[extractor]") {
  auto recs = fixture_recordings();
  REQUIRE_FALSE(recs.empty());
  auto extractor = make_plugin<Extractor>();
  const auto entities = config().loaded->entity_names();
  for (const auto& dir : recs) {
    Recording r = Recording::load(dir);
    NoProgress quiet;
    PoseTrack t = extractor->extract(r, entities, quiet);
    CHECK(t.entities == entities);
    CHECK(t.frames() == r.meta.frames);
    CHECK(t.data.cols() == 7 * static_cast<long>(entities.size()));
    // Every pose is either missing (NaN position) or finite: never half.
    for (int f = 0; f < t.frames(); ++f)
      for (int e = 0; e < static_cast<int>(entities.size()); ++e) {
        const Eigen::Vector3d p = t.pose(f, e).position;
        CHECK((p.allFinite() || p.array().isNaN().all()));
      }
  }
}

TEST_CASE("a segmenter's segments are ordered, non-overlapping and inside the recording",
          "[segmenter]") {
  auto recs = fixture_recordings();
  REQUIRE_FALSE(recs.empty());
  auto& c = config();
  auto segmenter = make_plugin<Segmenter>();
  NoProgress quiet;
  Session s(*c.loaded, *c.registry, quiet);
  const auto entities = c.loaded->entity_names();
  FeatureComputer fc(classifier_feature_specs(*c.loaded), entities, s.world());
  if (segmenter->trainable()) {
    std::vector<LabelledSeries> examples;
    for (const auto& dir : recs) {
      Recording r = Recording::load(dir);
      REQUIRE(r.labels);
      examples.push_back(
          {r.meta.participant, fc.compute(s.extractor().extract(r, entities, quiet)), *r.labels});
    }
    segmenter->train(examples);
  }
  for (const auto& dir : recs) {
    Recording r = Recording::load(dir);
    FeatureSeries f = fc.compute(s.extractor().extract(r, entities, quiet));
    check_segmentation(segmenter->segment(f, r), f.frames());
  }
}

TEST_CASE("a demo source is reproducible from its seed and writes loadable recordings",
          "[demo_source]") {
  auto& c = config();
  auto a = make_plugin<DemoSource>();
  auto b = make_plugin<DemoSource>();
  DemoRequest req;
  req.participants = 1;
  req.demos_per_participant = 2;
  req.seed = 11;
  NoProgress quiet;
  req.out_dir = temp_dir("src-a");
  auto first = a->produce(req, quiet);
  req.out_dir = temp_dir("src-b");
  auto second = b->produce(req, quiet);
  REQUIRE_FALSE(first.empty());
  REQUIRE(first.size() == second.size());
  for (size_t i = 0; i < first.size(); ++i) {
    Recording r = Recording::load(first[i]);
    CHECK(r.meta.frames > 0);
    CHECK(r.meta.task == c.loaded->task);
    for (const char* f : {"poses.csv", "labels.csv"})
      CHECK(file_bytes(first[i] / f) == file_bytes(second[i] / f));
  }
}

TEST_CASE("a condition learner models every shown action with ordered ranges",
          "[condition_learner]") {
  auto demos = fixture_demos();
  REQUIRE_FALSE(demos.empty());
  auto learner = make_plugin<ConditionLearner>();
  TaskModel m = learner->learn(demos);
  const int K = static_cast<int>(config().loaded->condition_features().size());
  CHECK(m.features == config().loaded->condition_features());
  CHECK(m.starts.size() == demos.size());
  std::set<std::string> shown;
  for (const auto& d : demos)
    for (const auto& s : d.segments) shown.insert(s.action);
  for (const auto& a : shown) CHECK(m.find_action(a) != nullptr);
  for (const auto& a : m.actions) {
    INFO(a.name);
    // F_pre(a) is F (paper §3.2.1) or a selection of it: each feature once.
    CHECK(a.pre.size() <= static_cast<size_t>(K));
    std::set<int> pre_features;
    for (const auto& cnd : a.pre) CHECK(pre_features.insert(cnd.feature).second);
    for (const auto* set : {&a.pre, &a.post})
      for (const auto& cnd : *set) {
        CHECK(cnd.feature >= 0);
        CHECK(cnd.feature < K);
        CHECK(cnd.range.lo <= cnd.range.hi);
      }
  }
  CHECK_FALSE(m.goal.empty());
  // adapt_adjacent only ever widens pre-conditions.
  TaskModel adapted = m;
  learner->adapt_adjacent(adapted);
  for (size_t i = 0; i < m.actions.size(); ++i)
    for (const auto& cnd : m.actions[i].pre) {
      const Condition* after = find_condition(adapted.actions[i].pre, cnd.feature);
      REQUIRE(after);
      CHECK(after->range.lo <= cnd.range.lo);
      CHECK(after->range.hi >= cnd.range.hi);
    }
}

namespace {
/// Self-simulation: an action that succeeds puts its post-condition features
/// at the middle of their ranges (the planner's own model of the world).
class ModelWorld final : public ActionRunner {
 public:
  ModelWorld(const TaskModel& m, std::vector<double>& f) : m_(m), f_(f) {}
  Status start(int a) override {
    for (const auto& c : m_.actions.at(a).post) f_[c.feature] = 0.5 * (c.range.lo + c.range.hi);
    ++started;
    return Status::Success;
  }
  Status update(int) override { return Status::Success; }
  void halt(int) override {}
  int started = 0;

 private:
  const TaskModel& m_;
  std::vector<double>& f_;
};
}  // namespace

TEST_CASE("a planner's tree ticks to SUCCESS from every start state it was built from",
          "[planner]") {
  auto demos = fixture_demos();
  REQUIRE_FALSE(demos.empty());
  auto& c = config();
  NoProgress quiet;
  Session s(*c.loaded, *c.registry, quiet);
  TaskModel m = s.learner().learn(demos);
  auto planner = make_plugin<Planner>();
  BehaviorTree tree = planner->build(m);
  REQUIRE_NOTHROW(tree.validate());
  for (size_t d = 0; d < m.starts.size(); ++d) {
    INFO("start state S(" << d << ")");
    std::vector<double> f(m.features.size(), 0.0);
    // Features S(d) leaves free keep the first frame's value of that demo.
    for (size_t k = 0; k < f.size(); ++k) f[k] = demos[d].features.values(0, static_cast<long>(k));
    for (const auto& cnd : m.starts[d]) f[cnd.feature] = 0.5 * (cnd.range.lo + cnd.range.hi);
    TreeExecutor ex(tree, static_cast<int>(f.size()));
    ModelWorld world(m, f);
    Status st = Status::Running;
    for (int t = 0; t < 200 && st != Status::Success; ++t) st = ex.tick(f.data(), world);
    CHECK(st == Status::Success);
  }
}

TEST_CASE("a backend's actions report RUNNING then SUCCESS or FAILURE, and can be halted",
          "[backend]") {
  auto& c = config();
  auto backend = make_plugin<Backend>();
  backend->bind_actions(c.loaded->actions);
  const auto entities = c.loaded->entity_names();
  backend->reset(3);
  PoseFrame frame = backend->observe(entities);
  REQUIRE(frame.poses.size() == entities.size());
  const double dt = 1.0 / c.loaded->execution.tick_hz;
  for (int a = 0; a < static_cast<int>(c.loaded->actions.size()); ++a) {
    INFO("action " << c.loaded->actions[a].name);
    backend->reset(3);
    Status st = backend->start(a);
    int steps = 0;
    while (st == Status::Running && steps < 100000) {
      backend->step(dt);
      st = backend->update(a);
      ++steps;
    }
    CHECK((st == Status::Success || st == Status::Failure));
  }
  // Halting a running action stops the robot where it is.
  for (int a = 0; a < static_cast<int>(c.loaded->actions.size()); ++a) {
    backend->reset(3);
    if (backend->start(a) != Status::Running) continue;
    backend->step(dt);
    backend->halt(a);
    PoseFrame before = backend->observe(entities);
    const double t0 = backend->time();
    for (int i = 0; i < 30; ++i) backend->step(dt);
    CHECK(backend->time() > t0);
    PoseFrame after = backend->observe(entities);
    for (size_t e = 0; e < entities.size(); ++e) {
      if (!c.loaded->entities[e].hand || !before.poses[e].valid()) continue;
      INFO("entity " << entities[e] << " after halting " << c.loaded->actions[a].name);
      CHECK((after.poses[e].position - before.poses[e].position).norm() < 1e-6);
    }
    break;
  }
}

TEST_CASE("a teacher answers every kind of question", "[teacher]") {
  auto& c = config();
  auto teacher = make_plugin<Teacher>();
  PluginPtr<Backend> backend;
  NoProgress quiet;
  Session s(*c.loaded, *c.registry, quiet);
  if (c.loaded->stage("backend")) {
    backend = s.make_backend("");
    backend->reset(1);
  }
  TeacherContext ctx;
  if (backend) {
    ctx.view.poses = backend->observe(c.loaded->entity_names());
    ctx.view.facts = backend->facts();
  }
  ctx.scratch_dir = temp_dir("teacher");
  Question q;
  q.kind = Question::Kind::ConfirmNextAction;
  q.action = c.loaded->actions.front().name;
  q.text = "I am trying to " + q.action + " next. Is that right?";
  REQUIRE_NOTHROW(teacher->ask(q, ctx));
  q.kind = Question::Kind::ChooseAction;
  for (const auto& a : c.loaded->actions) {
    q.options.push_back(a.name);
    q.infos.push_back(a.info);
  }
  q.suggestion = q.options.front();
  Answer ans = teacher->ask(q, ctx);
  CHECK(std::find(q.options.begin(), q.options.end(), ans.action) != q.options.end());
}

}  // namespace ilbert::conformance

namespace ilbert::conformance {
namespace {

TEST_CASE("a motion learner plans from where the hand is to its learned end, within the limits",
          "[motion_learner]") {
  auto demos = fixture_demos();
  REQUIRE_FALSE(demos.empty());
  Pipeline p = *config().loaded;
  REQUIRE(use_learned_motions(p, config().name) > 0);
  std::vector<MotionSample> samples;
  std::string key;
  for (const auto& a : p.actions) {
    if (a.motion.empty()) continue;
    for (const auto& d : demos)
      for (auto& s : motion_samples(p, d, a.motion_key())) samples.push_back(std::move(s));
    if (!samples.empty()) {
      key = a.motion_key();
      break;
    }
  }
  REQUIRE_FALSE(samples.empty());
  INFO("motion of " << key);
  auto learner = make_plugin<MotionLearner>();
  const std::vector<MotionSample> first(samples.begin(), samples.begin() + 1);
  const YAML::Node params = learner->learn(first, YAML::Node());
  // Learning on from those params takes the rest.
  const std::vector<MotionSample> rest(samples.begin() + 1, samples.end());
  const YAML::Node all = rest.empty() ? params : learner->learn(rest, params);
  const Eigen::Vector4d start = samples.front().points.row(0).transpose();
  const MotionLimits limits{0.25, 1.0, 0.2};
  for (const YAML::Node* n : {&params, &all}) {
    const auto w = learner->plan(*n, start, limits);
    REQUIRE(w.size() >= 2);
    CHECK(w.front().t == 0.0);
    CHECK((w.front().position - start.head<3>()).norm() < 1e-9);
    for (std::size_t k = 1; k < w.size(); ++k) {
      INFO("waypoint " << k);
      REQUIRE(w[k].position.allFinite());
      const double dt = w[k].t - w[k - 1].t;
      REQUIRE(dt > 0);
      CHECK((w[k].position - w[k - 1].position).norm() / dt <= limits.max_speed * (1 + 1e-6));
    }
    // The same params plan the same motion (a robot replans on every start).
    const auto again = learner->plan(*n, start, limits);
    CHECK(again.size() == w.size());
    CHECK((again.back().position - w.back().position).norm() == 0.0);
  }
  // Params it did not write are refused as an input error.
  CHECK_THROWS_AS(learner->plan(YAML::Load("{not: motion}"), start, limits), InputError);
}

}  // namespace
}  // namespace ilbert::conformance
