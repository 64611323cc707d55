#include "web_session.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <utility>

#include "http_error.hpp"
#include "ilbert/error.hpp"
#include "ilbert/files.hpp"
#include "ilbert/recording.hpp"

namespace ilbert::web {

namespace fs = std::filesystem;

namespace {

double wall_ms() {
  using namespace std::chrono;
  return duration<double, std::milli>(system_clock::now().time_since_epoch()).count();
}

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json range_json(const Range& r) { return json::array({number(r.lo), number(r.hi)}); }

json set_json(const ConditionSet& set, const std::vector<std::string>& features) {
  json o = json::object();
  for (const auto& c : set) o[features.at(c.feature)] = range_json(c.range);
  return o;
}

const char* role_name(ConditionRole r) {
  switch (r) {
    case ConditionRole::Goal:
      return "goal";
    case ConditionRole::Pre:
      return "pre";
    case ConditionRole::Post:
      return "post";
    case ConditionRole::Other:
      break;
  }
  return "other";
}

const char* kind_name(Question::Kind k) {
  switch (k) {
    case Question::Kind::ConfirmNextAction:
      return "confirm";
    case Question::Kind::ChooseAction:
      return "choose";
    case Question::Kind::ActionSucceeded:
      return "succeeded";
    case Question::Kind::Demonstrate:
      return "demonstrate";
    case Question::Kind::Contradiction:
      return "contradiction";
  }
  return "?";
}

json model_to_json(const LearnedModel& m, const Pipeline& p) {
  const auto& features = m.model.features;
  json actions = json::array();
  for (const auto& a : m.model.actions) {
    const int pi = p.action_index(a.name);
    actions.push_back({{"name", a.name},
                       {"info", pi >= 0 ? p.actions[static_cast<std::size_t>(pi)].info : ""},
                       {"pre", set_json(a.pre, features)},
                       {"post", set_json(a.post, features)}});
  }
  const auto contexts = classify_conditions(m.tree);
  json nodes = json::array();
  for (NodeId id : m.tree.preorder()) {
    const BtNode& n = m.tree.node(id);
    json j{
        {"id", id}, {"kind", node_kind_name(n.kind)}, {"name", n.name}, {"children", n.children}};
    if (n.kind == NodeKind::RangeCondition) {
      const auto& ctx = contexts.at(static_cast<std::size_t>(id));
      j["feature"] = n.feature;
      j["range"] = range_json(n.condition.range);
      j["role"] = role_name(ctx.role);
      if (ctx.action >= 0) j["of"] = m.model.actions.at(static_cast<std::size_t>(ctx.action)).name;
    }
    if (n.kind == NodeKind::Action) j["action"] = n.action_name;
    nodes.push_back(std::move(j));
  }
  return {{"task", m.task},
          {"revision", m.revision},
          {"features", features},
          {"actions", actions},
          {"goal", set_json(m.model.goal, features)},
          {"tree", {{"root", m.tree.root}, {"nodes", nodes}}}};
}

json question_json(const PendingQuestion& pq) {
  const Question& q = pq.question;
  json options = json::array();
  for (std::size_t i = 0; i < q.options.size(); ++i)
    options.push_back({{"name", q.options[i]}, {"info", i < q.infos.size() ? q.infos[i] : ""}});
  json values = json::object();
  for (std::size_t i = 0; i < q.feature_names.size() && i < q.feature_values.size(); ++i)
    values[q.feature_names[i]] = number(q.feature_values[i]);
  return {{"id", pq.id},
          {"kind", kind_name(q.kind)},
          {"text", q.text},
          {"action", q.action},
          {"suggestion", q.suggestion},
          {"options", options},
          {"failed_feature", q.failed_feature},
          {"values", values}};
}

}  // namespace

WebSession::WebSession(Session& session, fs::path model_dir, EventHub& hub, FolderLock lock)
    : session_(session),
      model_dir_(std::move(model_dir)),
      hub_(hub),
      entities_(session.pipeline().entity_names()),
      words_(session.pipeline()),
      lock_(std::move(lock)) {
  period_s_ = 1.0 / session_.pipeline().execution.tick_hz;
  if (const World* world = session_.world())
    scene_view_ = std::make_unique<SceneView>(*world, session_.pipeline(), words_);
  std::error_code ec;
  sweep_staging(model_dir_);  // left by a server killed during a learn; the lock is ours
  // A demonstration Start made and no Stop added (the server was stopped).
  std::vector<fs::path> unfinished;
  if (fs::is_directory(demos_dir(), ec))
    for (const auto& e : fs::directory_iterator(demos_dir(), ec))
      if (pending(e.path())) unfinished.push_back(e.path());
  for (const auto& d : unfinished) fs::remove_all(d, ec);
  if (fs::exists(model_dir_ / "conditions.yaml", ec)) {
    store_.emplace(ModelStore::open(model_dir_, session_.pipeline()));
    snapshot_model();
  }
  // Questions come on the run's thread while the model is still (the
  // engine waits for the answer): the snapshot of the model is taken then.
  DialogueChannel::process().set_observer([this](const PendingQuestion& pq, bool open) {
    if (!open) {
      hub_.publish("answered", json{{"id", pq.id}}.dump());
      return;
    }
    publish_model_if_changed();
    json q = question_json(pq);
    q["ms"] = wall_ms();
    {
      std::lock_guard lock(mu_);
      q["failed_node"] = last_failed_node_;
      if (store_ && last_failed_node_ >= 0 && last_failed_node_ < store_->model().tree.size()) {
        const BtNode& n = store_->model().tree.node(last_failed_node_);
        if (n.kind == NodeKind::RangeCondition) q["failed_range"] = range_json(n.condition.range);
      }
      question_words_ = question_words_locked(pq);
      question_words_id_ = pq.id;
      q["words"] = question_words_;
    }
    hub_.publish("question", q.dump());
  });
}

WebSession::~WebSession() {
  stop_run();
  DialogueChannel::process().set_observer({});
}

void WebSession::require_idle(const char* what) {
  if (running_) throw HttpError(409, std::string(what) + ": a run is going on; stop it first");
}

json WebSession::state() {
  json s;
  const Pipeline& p = session_.pipeline();
  const json actions = words_.actions_json();
  json scenarios = json::array();
  for (const auto& sc : p.scenarios)
    scenarios.push_back({{"name", sc.name}, {"description", sc.description}});
  std::string profile;
  if (const StageSpec* d = p.stage("demos"))
    if (d->params && d->params["profile"]) profile = d->params["profile"].as<std::string>();
  s["pipeline"] = {{"task", p.task},
                   {"description", p.description},
                   {"actions", actions},
                   {"features", words_.features_json()},
                   {"entities", entities_},
                   {"scenarios", scenarios},
                   {"tick_hz", p.execution.tick_hz},
                   {"default_profile", profile},
                   {"synthetic", p.stage("demos") != nullptr}};
  s["demos"] = demos();
  s["model"] = model();
  {
    std::lock_guard lock(mu_);
    s["run"] = run_state_locked();
  }
  if (auto pq = DialogueChannel::process().pending()) {
    s["question"] = question_json(*pq);
    std::lock_guard lock(mu_);
    // Made on the run's thread when the question was raised; in the moment
    // before that, words without the failing ranges (an HTTP thread never
    // reads the model a run owns).
    s["question"]["words"] = question_words_id_ == pq->id
                                 ? question_words_
                                 : words_.question(pq->question, {}, previous_answer_);
  }
  return s;
}

json WebSession::question_words_locked(const PendingQuestion& pq) const {
  const Question& q = pq.question;
  std::vector<std::pair<std::string, Range>> failing;
  if (store_) {
    const LearnedModel& m = store_->model();
    const auto& features = m.model.features;
    auto value_of = [&](int f) {
      for (std::size_t i = 0; i < q.feature_names.size() && i < q.feature_values.size(); ++i)
        if (q.feature_names[i] == features.at(static_cast<std::size_t>(f)))
          return q.feature_values[i];
      return std::numeric_limits<double>::quiet_NaN();
    };
    const ActionModel* action = q.action.empty() ? nullptr : m.model.find_action(q.action);
    if (!q.failed_feature.empty()) {
      std::optional<Range> r;
      if (last_failed_node_ >= 0 && last_failed_node_ < m.tree.size()) {
        const BtNode& n = m.tree.node(last_failed_node_);
        if (n.kind == NodeKind::RangeCondition && n.feature == q.failed_feature)
          r = n.condition.range;
      }
      if (!r && action)
        for (const auto& c : action->pre)
          if (features.at(static_cast<std::size_t>(c.feature)) == q.failed_feature) r = c.range;
      if (r) failing.emplace_back(q.failed_feature, *r);
    } else if (q.kind == Question::Kind::ActionSucceeded && action) {
      for (const auto& c : action->post)
        if (!c.range.contains(value_of(c.feature)))
          failing.emplace_back(features.at(static_cast<std::size_t>(c.feature)), c.range);
    }
  }
  json w = words_.question(q, failing, previous_answer_);
  if (q.kind == Question::Kind::Demonstrate && !wanted_action_.empty()) w["start"] = wanted_action_;
  return w;
}

json WebSession::model() {
  std::lock_guard lock(mu_);
  return model_json_.is_null() ? json(nullptr) : model_json_;
}

json WebSession::run_state_locked() const {
  return {{"running", running_},
          {"paused", paused_.load()},
          {"scenario", current_.scenario},
          {"seed", current_.seed},
          {"speed", current_.speed},
          {"recording", recording_profile_ ? json(*recording_profile_) : json(nullptr)},
          {"take", take_json_locked()},
          {"last", last_run_},
          {"tick", tick_json_}};
}

void WebSession::snapshot_model() {
  model_json_ = model_to_json(store_->model(), session_.pipeline());
  model_json_revision_ = store_->model().revision;
}

void WebSession::publish_model(const json& snapshot) {
  hub_.publish("model", snapshot.dump());
  hub_.publish("history", "{}");  // every model change is a history line
}

void WebSession::publish_model_if_changed() {
  json snapshot;
  {
    std::lock_guard lock(mu_);
    if (!store_ || store_->model().revision == model_json_revision_) return;
    snapshot_model();
    snapshot = model_json_;
  }
  publish_model(snapshot);
}

// ---------------------------------------------------------------------------
// Runs

json WebSession::scene_json(const Backend& backend, PoseFrame* frame) const {
  const PoseFrame f = backend.observe(entities_);
  if (frame) *frame = f;
  json entities = json::array();
  for (std::size_t i = 0; i < f.poses.size() && i < entities_.size(); ++i) {
    const Pose& p = f.poses[i];
    entities.push_back(
        {entities_[i], number(p.position.x()), number(p.position.y()), number(p.position.z())});
  }
  const auto facts = backend.facts();
  return {{"entities", entities}, {"facts", facts}, {"sees", words_.facts(facts)}};
}

json WebSession::run(const RunRequest& request) {
  std::lock_guard lock(mu_);
  require_idle("run");
  if (!store_) throw HttpError(409, "run: learn a model first");
  if (!request.scenario.empty() && !session_.pipeline().scenario(request.scenario))
    throw HttpError(400, "run: unknown scenario '" + request.scenario + "'");
  if (runner_.joinable()) runner_.join();
  stop_ = false;
  paused_ = false;
  running_ = true;
  current_ = request;
  last_run_ = nullptr;
  last_failed_node_ = -1;
  DialogueChannel::process().open();
  runner_ = std::thread([this, request] { run_thread(request); });
  hub_.publish("run", run_state_locked().dump());
  return run_state_locked();
}

void WebSession::run_thread(RunRequest request) {
  json ended;
  try {
    auto teacher = session_.make_teacher("web_teacher", request.scenario);
    Refiner refiner(session_, *store_, *teacher);
    ExecuteOptions eo;
    eo.scenario = request.scenario;
    eo.seed = request.seed;
    eo.on_step = [this](const Backend& b) { step_scene_ = scene_json(b, &step_frame_); };
    eo.on_tick = [this](const TickReport& r, const std::vector<double>& v) { on_tick(r, v); };
    eo.on_motion = [this](const Trajectory& t) {
      if (scene_view_) scene_view_->set_motion(t);
    };
    next_tick_ = std::chrono::steady_clock::now();
    RefinementReport r = refiner.execute(eo);
    ended = {{"outcome", r.execution.success ? "success" : "failed"},
             {"success", r.execution.success},
             {"ticks", r.execution.ticks},
             {"seconds", r.execution.seconds},
             {"failure", r.execution.failure},
             {"questions", r.questions},
             {"changes", r.records.size()},
             {"actions_started", r.execution.actions_started}};
  } catch (const RunStopped&) {
    ended = {{"outcome", "stopped"}};
  } catch (const TaskError& e) {
    ended = {{"outcome", stop_ ? "stopped" : "error"}, {"failure", e.what()}};
  } catch (const std::exception& e) {
    spdlog::error("run: {}", e.what());
    ended = {{"outcome", "error"}, {"failure", e.what()}};
  }
  publish_model_if_changed();
  json state;
  {
    std::lock_guard lock(mu_);
    running_ = false;
    last_run_ = ended;
    state = run_state_locked();
  }
  hub_.publish("run", state.dump());
}

void WebSession::on_tick(const TickReport& r, const std::vector<double>& values) {
  if (stop_) throw RunStopped{};
  if (paused_) {
    std::unique_lock lock(pause_mu_);
    pause_cv_.wait(lock, [&] { return !paused_ || stop_; });
    if (stop_) throw RunStopped{};
    next_tick_ = std::chrono::steady_clock::now();
  }
  publish_model_if_changed();
  json t{{"tick", r.tick},
         {"status", status_name(r.status)},
         {"running", r.running_node},
         {"failed", r.failed_condition},
         {"values", json::array()},
         {"scene", std::move(step_scene_)}};
  for (double v : values) t["values"].push_back(number(v));
  t["ms"] = wall_ms();
  if (scene_view_) {
    if (r.running_action < 0) scene_view_->set_motion(Trajectory{});  // the path ended with it
    scene_view_->update(r.tick, step_frame_);
  }
  {
    std::lock_guard lock(mu_);
    last_failed_node_ = r.failed_condition;
    tick_json_ = t;
  }
  hub_.publish_tick(t.dump());
  // Real time at `speed`: after a question (or any stall) the clock starts
  // anew instead of racing to catch up.
  const auto now = std::chrono::steady_clock::now();
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(period_s_ / current_.speed));
  if (next_tick_ + 4 * period < now) next_tick_ = now;
  next_tick_ += period;
  std::this_thread::sleep_until(next_tick_);
}

json WebSession::pause(bool paused) {
  std::lock_guard lock(mu_);
  if (!running_) throw HttpError(409, "pause: no run is going on");
  {
    std::lock_guard p(pause_mu_);
    paused_ = paused;
  }
  pause_cv_.notify_all();
  json s = run_state_locked();
  hub_.publish("run", s.dump());
  return s;
}

void WebSession::stop_run() {
  stop_ = true;
  { std::lock_guard p(pause_mu_); }
  pause_cv_.notify_all();
  DialogueChannel::process().close();
  if (runner_.joinable()) runner_.join();
  DialogueChannel::process().open();
}

json WebSession::stop() {
  stop_run();
  std::lock_guard lock(mu_);
  return run_state_locked();
}

json WebSession::reset(const RunRequest& request) {
  stop_run();
  std::lock_guard lock(mu_);
  if (!request.scenario.empty() && !session_.pipeline().scenario(request.scenario))
    throw HttpError(400, "reset: unknown scenario '" + request.scenario + "'");
  auto backend = session_.make_backend(request.scenario);
  backend->reset(request.seed);
  current_ = request;
  last_run_ = nullptr;
  PoseFrame frame;
  tick_json_ = {
      {"tick", 0},      {"status", "IDLE"},        {"running", -1},
      {"failed", -1},   {"values", json::array()}, {"scene", scene_json(*backend, &frame)},
      {"ms", wall_ms()}};
  if (scene_view_) {
    scene_view_->set_motion(Trajectory{});
    scene_view_->update(0, frame);
  }
  hub_.publish_tick(tick_json_.dump());
  json s = run_state_locked();
  hub_.publish("run", s.dump());
  return s;
}

SceneView::Picture WebSession::scene_picture(SceneView::View view) {
  if (!scene_view_) throw HttpError(404, "scene: the pipeline has no world to draw");
  return scene_view_->picture(view);
}

// ---------------------------------------------------------------------------
// History and the dialogue

json WebSession::history() {
  // What is on disk: the page shows exactly what a restart would replay.
  json out = json::array();
  std::ifstream in(model_dir_ / "history.jsonl");
  for (std::string line; std::getline(in, line);) {
    json j = json::parse(line, nullptr, false);
    if (j.is_discarded()) continue;  // a line being written
    j.erase("tree_before");
    j.erase("tree_after");
    j.erase("tree_before_xml");
    j.erase("tree_after_xml");
    j["words"] = words_.history(j);
    out.push_back(std::move(j));
  }
  return out;
}

json WebSession::undo() {
  json snapshot;
  {
    std::lock_guard lock(mu_);
    require_idle("undo");
    if (!store_) throw HttpError(409, "undo: there is no model");
    if (!store_->undo_last()) throw HttpError(409, "undo: nothing to undo");
    snapshot_model();
    snapshot = model_json_;
  }
  publish_model(snapshot);
  return snapshot;
}

json WebSession::answer(long id, const DialogueReply& reply) {
  auto& channel = DialogueChannel::process();
  const auto pq = channel.pending();
  if (!pq || pq->id != id)
    throw HttpError(409, "question " + std::to_string(id) + " is not open (already answered?)");
  const Question& q = pq->question;
  auto known = [&](const std::string& a) {
    return std::find(q.options.begin(), q.options.end(), a) != q.options.end();
  };
  const Pipeline& p = session_.pipeline();
  DialogueReply sent = reply;
  std::string wanted;  // an action of the task the model has not learned yet
  if (q.kind == Question::Kind::ChooseAction && !reply.action.empty() &&
      reply.action != kTaskDone && !known(reply.action)) {
    if (p.action_index(reply.action) < 0)
      throw HttpError(400, "answer: '" + reply.action + "' is not an action of the task");
    // The page offers every action of the task; one the robot never learned
    // is shown to it: "none of these", the next question asks for the
    // demonstration, which starts with it.
    wanted = reply.action;
    sent.action.clear();
  }
  if (q.kind == Question::Kind::Demonstrate) {
    for (const auto& a : reply.show)
      if (!known(a)) throw HttpError(400, "answer: '" + a + "' is not an action of the pipeline");
    for (const auto& e : reply.keep)
      if (std::find(entities_.begin(), entities_.end(), e) == entities_.end())
        throw HttpError(400, "answer: '" + e + "' is not an entity of the pipeline");
  }
  std::string said = words_.answered(q, reply.yes, reply.action);
  if (!wanted.empty()) said += " The robot has not learned it yet: please show it.";
  std::string before_said, before_wanted;
  {
    // Before the answer: the engine's next question may come at once.
    std::lock_guard lock(mu_);
    before_said = std::exchange(previous_answer_, said);
    before_wanted = std::exchange(wanted_action_, wanted);
  }
  if (!channel.answer(id, sent)) {
    std::lock_guard lock(mu_);
    previous_answer_ = before_said;
    wanted_action_ = before_wanted;
    throw HttpError(409, "question " + std::to_string(id) + " was answered by another page");
  }
  return {{"accepted", id}};
}

}  // namespace ilbert::web
