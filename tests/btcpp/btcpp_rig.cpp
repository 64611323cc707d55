#include "btcpp_rig.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "ilbert/bt_export.hpp"
#include "ilbert_btcpp/nodes.hpp"

#include <behaviortree_cpp/xml_parsing.h>

namespace ilbert::test {

namespace fs = std::filesystem;

std::vector<fs::path> shipped_pipelines() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(source_dir() / "pipelines"))
    if (e.is_regular_file() && e.path().extension() == ".yaml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

namespace {

bool renders_frames(const Session& session) {
  const auto* demos = session.pipeline().stage("demos");
  return demos && demos->plugin == "synthetic_rgbd";
}

}  // namespace

fs::path rgbd_model() { return fs::path(ILBERT_BINARY_DIR) / "test-output" / "rgbd_run" / "model"; }

std::string why_skipped(const Session& session) {
  return renders_frames(session)
             ? "its demonstrations are rendered RGB-D frames; its tree is checked from the "
               "rgbd_run test's model (" +
                   rgbd_model().string() + ")"
             : "no demonstrations";
}

std::optional<LearnedModel> learn_for_btcpp(Session& session, const fs::path& dir) {
  if (renders_frames(session)) return std::nullopt;
  DemoRequest req;
  req.out_dir = dir / "recordings";
  req.demos_per_participant = session.pipeline().demos_per_participant;
  req.seed = 1;
  return session.learn(session.prepare_all(session.make_demos(req)));
}

std::string exported_xml(const LearnedModel& model) {
  std::vector<std::string> actions;
  for (const auto& a : model.model.actions) actions.push_back(a.name);
  // As save_model: the nodes of an action with a learned motion name it.
  std::map<std::string, std::string> motions;
  for (const auto& a : actions)
    for (const auto& m : model.motions)
      if (a == m.name || a.rfind(m.name + "(", 0) == 0) motions[a] = m.name;
  return to_btcpp_xml(model.tree, model.model.features, actions, {}, motions);
}

std::vector<std::vector<double>> recorded_features(Session& session, const LearnedModel& model,
                                                   const std::string& scenario,
                                                   std::uint64_t seed) {
  std::vector<std::vector<double>> out;
  ExecuteOptions eo;
  eo.scenario = scenario;
  eo.seed = seed;
  eo.on_tick = [&](const TickReport&, const std::vector<double>& f) { out.push_back(f); };
  session.execute(model, eo);
  return out;
}

int scripted_ticks(int index) { return 2 + (index * 5) % 9; }

namespace {

// BT.CPP's Timeout halts its child from a timer thread.
std::mutex events_mutex;

std::string status_text(Status s) { return status_name(s); }

/// ilbert's side: the scripted actions as an ActionRunner.
class ScriptedRunner : public ActionRunner {
 public:
  ScriptedRunner(const std::vector<std::string>& names, Trace& trace, const long& tick)
      : names_(names), trace_(trace), tick_(tick), done_(names.size(), 0) {}
  Status start(int a) override {
    trace_.events.push_back(std::to_string(tick_) + " start " + names_.at(a));
    done_.at(a) = 0;
    return Status::Running;
  }
  Status update(int a) override {
    return ++done_.at(a) >= scripted_ticks(a) ? Status::Success : Status::Running;
  }
  void halt(int a) override {
    trace_.events.push_back(std::to_string(tick_) + " halt " + names_.at(a));
  }

 private:
  const std::vector<std::string>& names_;
  Trace& trace_;
  const long& tick_;
  std::vector<int> done_;
};

/// BT.CPP's side: the same script as a StatefulActionNode.
class ScriptedAction : public BT::StatefulActionNode {
 public:
  /// A skill's node (`roles` not empty) reads its binding from its ports:
  /// <reach object="cube"/> runs reach(object=cube) of `model`.
  ScriptedAction(const std::string& name, const BT::NodeConfig& config, std::string action,
                 int index, Trace* trace, const std::atomic<long>* tick,
                 std::vector<std::string> roles = {}, const TaskModel* model = nullptr)
      : BT::StatefulActionNode(name, config),
        action_(std::move(action)),
        index_(index),
        trace_(trace),
        tick_(tick),
        roles_(std::move(roles)),
        model_(model) {}
  static BT::PortsList providedPorts() { return {}; }
  BT::NodeStatus onStart() override {
    if (!roles_.empty() && index_ < 0) {
      std::string bound = action_ + "(";
      for (std::size_t i = 0; i < roles_.size(); ++i)
        bound += (i ? "," : "") + roles_[i] + "=" + getInput<std::string>(roles_[i]).value();
      action_ = bound + ")";
      index_ = model_->action_index(action_);
    }
    {
      const std::lock_guard<std::mutex> lock(events_mutex);
      trace_->events.push_back(std::to_string(tick_->load()) + " start " + action_);
      if (const auto m = getInput<std::string>("motion")) trace_->motions.insert(m.value());
    }
    done_ = 0;
    return BT::NodeStatus::RUNNING;
  }
  BT::NodeStatus onRunning() override {
    return ++done_ >= scripted_ticks(index_) ? BT::NodeStatus::SUCCESS : BT::NodeStatus::RUNNING;
  }
  void onHalted() override {
    const std::lock_guard<std::mutex> lock(events_mutex);
    trace_->events.push_back(std::to_string(tick_->load()) + " halt " + action_);
  }

 private:
  std::string action_;
  int index_;
  Trace* trace_;
  const std::atomic<long>* tick_;
  std::vector<std::string> roles_;
  const TaskModel* model_;
  int done_ = 0;
};

class SequenceSource : public btcpp::FeatureSource {
 public:
  SequenceSource(std::vector<std::string> names, const std::vector<double>* const* current)
      : names_(std::move(names)), current_(current) {}
  std::vector<std::string> names() const override { return names_; }
  void request(std::vector<double>& values) override { values = **current_; }

 private:
  std::vector<std::string> names_;
  const std::vector<double>* const* current_;
};

std::string bt_status(BT::NodeStatus s) {
  switch (s) {
    case BT::NodeStatus::SUCCESS:
      return status_text(Status::Success);
    case BT::NodeStatus::FAILURE:
      return status_text(Status::Failure);
    case BT::NodeStatus::RUNNING:
      return status_text(Status::Running);
    default:
      return status_text(Status::Idle);
  }
}

/// ilbert_btcpp's nodes reading `*current`, and the model's actions scripted.
void register_all(BT::BehaviorTreeFactory& factory, const LearnedModel& model, Trace& trace,
                  const std::atomic<long>& tick, const std::vector<double>*& current) {
  btcpp::register_nodes(factory, std::make_shared<SequenceSource>(model.model.features, &current));
  std::set<std::string> skills;
  for (int i = 0; i < static_cast<int>(model.model.actions.size()); ++i) {
    const std::string& name = model.model.actions[i].name;
    const auto open = name.find('(');
    if (open == std::string::npos) {
      bool learned = false;
      for (const auto& m : model.motions) learned = learned || m.name == name;
      if (learned)  // its nodes carry the motion's reference as a port
        factory.registerNodeType<ScriptedAction>(name, {BT::InputPort<std::string>("motion")}, name,
                                                 i, &trace, &tick);
      else
        factory.registerNodeType<ScriptedAction>(name, name, i, &trace, &tick);
      continue;
    }
    // A skill's binding, skill(role=value,...): one node type per skill,
    // its roles as input ports (bt.xml, docs/pipeline.md).
    const std::string skill = name.substr(0, open);
    if (!skills.insert(skill).second) continue;
    std::vector<std::string> roles;
    BT::PortsList ports;
    std::string rest = name.substr(open + 1, name.size() - open - 2);
    while (!rest.empty()) {
      const auto comma = rest.find(',');
      const std::string item = rest.substr(0, comma);
      roles.push_back(item.substr(0, item.find('=')));
      ports.insert(BT::InputPort<std::string>(roles.back()));
      rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    }
    factory.registerNodeType<ScriptedAction>(skill, ports, skill, -1, &trace, &tick, roles,
                                             &model.model);
  }
}

/// `xml` loaded in BT.CPP with the rig's nodes; the trace, the tick count and
/// the feature vector those nodes read live here, beside the tree (declared
/// after the factory, so the tree goes first).
struct LoadedInBtcpp {
  Trace trace;
  std::atomic<long> tick = 0;
  const std::vector<double>* current = nullptr;
  BT::BehaviorTreeFactory factory;
  BT::Tree tree;

  LoadedInBtcpp(const LearnedModel& model, const std::string& xml) {
    register_all(factory, model, trace, tick, current);
    tree = factory.createTreeFromText(xml);
  }
};

}  // namespace

std::string written_by_btcpp(const LearnedModel& model, const std::string& xml, bool metadata) {
  const LoadedInBtcpp bt(model, xml);
  return BT::WriteTreeToXML(bt.tree, metadata, metadata);
}

Trace tick_ilbert(const LearnedModel& model, const std::vector<std::vector<double>>& sequence,
                  double tick_hz) {
  Trace trace;
  long tick = 0;
  std::vector<std::string> names;
  for (const auto& a : model.model.actions) names.push_back(a.name);
  ScriptedRunner runner(names, trace, tick);
  TreeExecutor ex(model.tree, static_cast<int>(model.model.features.size()), tick_hz);
  // BT.CPP 4.10 as the rig runs it: ReactiveSequence/ReactiveFallback's
  // throw_if_multiple_running is off by default, so a second RUNNING child
  // is ticked on, not rejected (an edited tree can do that).
  ex.set_strict(false);
  for (const auto& f : sequence) {
    ++tick;
    try {
      trace.status.push_back(status_text(ex.tick(f.data(), runner)));
    } catch (const LogicError&) {
      // A tree BT.CPP would throw on at this tick (two RUNNING children of a
      // reactive control): the same verdict is expected of BT.CPP.
      trace.status.push_back("REJECTED");
      trace.rejected = true;
      return trace;
    }
  }
  ex.halt(runner);  // the end: a running action is halted in both runtimes
  return trace;
}

Trace tick_btcpp(const LearnedModel& model, const std::string& xml,
                 const std::vector<std::vector<double>>& sequence, double tick_hz) {
  LoadedInBtcpp bt(model, xml);
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(tick_hz > 0 ? 1.0 / tick_hz : 0.0));
  auto next = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    bt.tick = static_cast<long>(i) + 1;
    bt.current = &sequence[i];
    BT::NodeStatus s;
    try {
      s = bt.tree.tickExactlyOnce();
    } catch (const BT::LogicError&) {
      const std::lock_guard<std::mutex> lock(events_mutex);
      bt.trace.status.push_back("REJECTED");
      bt.trace.rejected = true;
      return bt.trace;
    }
    {
      const std::lock_guard<std::mutex> lock(events_mutex);
      bt.trace.status.push_back(bt_status(s));
    }
    if (tick_hz <= 0) continue;
    bt.tick = static_cast<long>(i) + 2;  // what the timer halts before the next tick counts there
    next += period;
    std::this_thread::sleep_until(next);
  }
  bt.tick = static_cast<long>(sequence.size());
  bt.tree.haltTree();  // the end: a running action is halted in both runtimes
  return bt.trace;
}

LearnedModel with_tree(const LearnedModel& model, const std::string& xml) {
  LearnedModel m = model;
  std::vector<std::string> actions;
  for (const auto& a : model.model.actions) actions.push_back(a.name);
  m.tree = from_btcpp_xml(xml, "edited.xml");
  bind_names(m.tree, model.model.features, actions, "edited.xml");
  return m;
}

}  // namespace ilbert::test
