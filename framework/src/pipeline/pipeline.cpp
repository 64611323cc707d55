// Reading a pipeline file: schema first, then cross references, every problem
// collected with its line and column.
#include <fstream>
#include <set>
#include <sstream>

#include "core/embedded_schemas.hpp"
#include "ilbert/files.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert/plugin_registry.hpp"
#include "ilbert/schema.hpp"
#include "ilbert/teacher.hpp"
#include "ilbert/world.hpp"

namespace ilbert {

namespace fs = std::filesystem;

const std::vector<std::string>& stage_roles() {
  static const std::vector<std::string> roles = {"demos",  "extractor", "segmenter", "learner",
                                                 "motion", "planner",   "backend",   "teacher"};
  return roles;
}

namespace {

PluginKind kind_for_role(const std::string& role) {
  for (PluginKind k : {PluginKind::DemoSource, PluginKind::Extractor, PluginKind::Segmenter,
                       PluginKind::ConditionLearner, PluginKind::Planner, PluginKind::Backend,
                       PluginKind::Teacher, PluginKind::MotionLearner})
    if (role == stage_role(k)) return k;
  throw LogicError("unknown stage role " + role);
}

FeatureUse parse_use(const std::string& s) {
  if (s == "classifier") return FeatureUse::Classifier;
  if (s == "both") return FeatureUse::Both;
  if (s == "check") return FeatureUse::Check;
  return FeatureUse::Condition;
}

Range parse_range(const YAML::Node& n) { return Range{n[0].as<double>(), n[1].as<double>()}; }

// Every combination of the role values (roles in declaration order, the last
// varying fastest); one empty binding without roles.
std::vector<RoleBinding> role_bindings(const YAML::Node& roles) {
  std::vector<RoleBinding> out{RoleBinding{}};
  if (!roles) return out;
  for (const auto& kv : roles) {
    std::vector<RoleBinding> next;
    for (const auto& b : out)
      for (const auto& v : kv.second) {
        RoleBinding e = b;
        e.emplace_back(kv.first.as<std::string>(), v.as<std::string>());
        next.push_back(std::move(e));
      }
    out = std::move(next);
  }
  return out;
}

std::string substitute(std::string text, const RoleBinding& binding) {
  for (const auto& [role, value] : binding) {
    const std::string key = "{" + role + "}";
    for (auto at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size()))
      text.replace(at, key.size(), value);
  }
  return text;
}

// A copy of `node` with {role} replaced in every string scalar.
YAML::Node substitute(const YAML::Node& node, const RoleBinding& binding) {
  if (binding.empty()) return node;
  if (node.IsScalar()) {
    YAML::Node out = clone_with_marks(node);
    const std::string text = node.Scalar();
    if (text.find('{') != std::string::npos) out = substitute(text, binding);
    return out;
  }
  if (node.IsSequence()) {
    YAML::Node out(YAML::NodeType::Sequence);
    for (const auto& item : node) out.push_back(substitute(item, binding));
    return out;
  }
  if (node.IsMap()) {
    YAML::Node out(YAML::NodeType::Map);
    for (const auto& kv : node) out[kv.first.as<std::string>()] = substitute(kv.second, binding);
    return out;
  }
  return YAML::Clone(node);
}

// The {role} placeholders left in `text` after substitution (unknown roles).
std::string leftover_placeholder(const std::string& text) {
  const auto open = text.find('{');
  if (open == std::string::npos) return {};
  const auto close = text.find('}', open);
  return text.substr(open, close == std::string::npos ? std::string::npos : close - open + 1);
}

class Checker {
 public:
  explicit Checker(std::string file) : file_(std::move(file)) {}
  void add(const YAML::Node& at, const std::string& msg) {
    errors_.emplace_back(location_of(at, file_), msg);
  }
  void add(InputError e) { errors_.push_back(std::move(e)); }
  void add_all(const std::vector<InputError>& es) {
    errors_.insert(errors_.end(), es.begin(), es.end());
  }
  bool empty() const { return errors_.empty(); }
  [[noreturn]] void raise() {
    std::stable_sort(errors_.begin(), errors_.end(), [](const InputError& a, const InputError& b) {
      return std::tuple(a.where().file, a.where().line, a.where().column) <
             std::tuple(b.where().file, b.where().line, b.where().column);
    });
    throw InputErrors(std::move(errors_));
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::vector<InputError> errors_;
};

// The first placeholder left in any string scalar of `node`.
std::string leftover_placeholder(const YAML::Node& node) {
  if (node.IsScalar()) return leftover_placeholder(node.Scalar());
  std::string found;
  if (node.IsSequence())
    for (const auto& item : node)
      if (found.empty()) found = leftover_placeholder(item);
  if (node.IsMap())
    for (const auto& kv : node)
      if (found.empty()) found = leftover_placeholder(kv.second);
  return found;
}

}  // namespace

Pipeline load_pipeline(const fs::path& path, const PluginRegistry* registry) {
  Pipeline p;
  std::error_code ec;
  p.file = fs::absolute(path, ec);
  p.dir = p.file.parent_path();
  const std::string file = path.string();
  p.root = load_yaml_file(path);
  Checker check(file);

  static const JsonSchema schema = JsonSchema::parse(k_pipeline_schema, "pipeline.schema.json");
  auto schema_errors = schema.validate(p.root, file);
  if (!schema_errors.empty()) {
    // The structure is wrong; cross references would only repeat the problem.
    check.add_all(schema_errors);
    check.raise();
  }
  const YAML::Node& root = p.root;
  p.task = root["task"].as<std::string>();
  if (root["description"]) p.description = root["description"].as<std::string>();

  // Entities.
  std::set<std::string> names;
  auto add_entities = [&](const YAML::Node& list, bool hand) {
    if (!list) return;
    for (const auto& n : list) {
      std::string name = n.as<std::string>();
      if (!names.insert(name).second) check.add(n, "duplicate entity '" + name + "'");
      p.entities.push_back(EntitySpec{name, hand, location_of(n, file)});
    }
  };
  add_entities(root["entities"]["objects"], false);
  add_entities(root["entities"]["hand"], true);

  // Features.
  std::set<std::string> feature_names;
  for (const auto& f : root["features"])
    for (const RoleBinding& binding : role_bindings(f["roles"])) {
      FeatureSpec spec;
      const std::string declared = f["name"].as<std::string>();
      spec.name = substitute(declared, binding);
      spec.kind = f["kind"].as<std::string>();
      spec.where = location_of(f, file);
      if (f["roles"]) {
        spec.family = declared;
        spec.binding = binding;
        for (const auto& [role, value] : binding)
          if (declared.find("{" + role + "}") == std::string::npos)
            check.add(f["name"], "feature family '" + declared + "' must name its role {" + role +
                                     "}: its members would share one name");
      }
      if (const std::string left = leftover_placeholder(spec.name); !left.empty()) {
        check.add(f["name"], "feature '" + declared + "' names " + left + ", not one of its roles");
        continue;
      }
      if (!feature_names.insert(spec.name).second)
        check.add(f["name"], "duplicate feature '" + spec.name + "'");
      const size_t want = spec.kind == "velocity" ? 1 : 2;
      if (f["of"].size() != want)
        check.add(f["of"], "feature '" + spec.name + "' of kind " + spec.kind + " takes " +
                               std::to_string(want) + " entit" + (want == 1 ? "y" : "ies") +
                               ", got " + std::to_string(f["of"].size()));
      for (const auto& o : f["of"]) {
        std::string e = substitute(o.as<std::string>(), binding);
        spec.of.push_back(e);
        int idx = p.entity_index(e);
        if (idx < 0) check.add(o, "feature '" + spec.name + "' uses unknown entity '" + e + "'");
        spec.operands.push_back(idx);
      }
      if (f["use"]) spec.use = parse_use(f["use"].as<std::string>());
      if (f["clamp"]) spec.clamp = parse_range(f["clamp"]);
      if (f["valid"]) spec.valid = parse_range(f["valid"]);
      for (auto [key, r] : {std::pair{"clamp", spec.clamp}, std::pair{"valid", spec.valid}})
        if (r && r->lo > r->hi) check.add(f[key], std::string(key) + " range has lo > hi");
      if (f["tau"]) spec.tau = f["tau"].as<double>();
      spec.smooth = f["smooth"] ? f["smooth"].as<int>() : 5;
      if (f["contact_margin"]) spec.contact_margin = f["contact_margin"].as<double>();
      if (f["says"]) spec.says = substitute(f["says"].as<std::string>(), binding);
      p.features.push_back(std::move(spec));
    }
  if (p.condition_features().empty())
    check.add(root["features"],
              "no feature has use condition or both: nothing to learn conditions on");

  // Actions.
  std::set<std::string> action_names;
  for (const auto& a : root["actions"])
    for (const RoleBinding& binding : role_bindings(a["roles"])) {
      ActionSpec spec;
      const std::string declared = a["name"].as<std::string>();
      spec.name = a["roles"] ? bound_name(declared, binding) : declared;
      if (a["roles"]) {
        spec.skill = declared;
        spec.binding = binding;
      }
      spec.primitive = a["primitive"].as<std::string>();
      spec.params =
          a["params"] ? substitute(a["params"], binding) : YAML::Node(YAML::NodeType::Map);
      if (a["info"]) spec.info = substitute(a["info"].as<std::string>(), binding);
      if (a["label"]) spec.label = substitute(a["label"].as<std::string>(), binding);
      if (a["timeout"]) spec.timeout = a["timeout"].as<double>();
      spec.where = location_of(a, file);
      // Resolved with the stages below (set_motion): "learned" names stages.motion.
      if (a["motion"]) spec.motion = a["motion"].as<std::string>();
      spec.motion_where = a["motion"] ? location_of(a["motion"], file) : spec.where;
      std::string left = leftover_placeholder(spec.params);
      if (left.empty()) left = leftover_placeholder(spec.info);
      if (a["roles"] && !left.empty() && binding == role_bindings(a["roles"]).front())
        check.add(a, "action '" + declared + "' names " + left + ", not one of its roles");
      if (!action_names.insert(spec.name).second)
        check.add(a["name"], "duplicate action '" + spec.name + "'");
      if (spec.name == kTaskDone)
        check.add(a["name"],
                  "action name '" + spec.name +
                      "' is reserved: it is the teacher's answer 'the task is finished'");
      p.actions.push_back(std::move(spec));
    }

  // World.
  if (root["world"]) {
    p.world = p.resolve(root["world"].as<std::string>());
    if (!fs::is_regular_file(p.world, ec)) {
      check.add(root["world"], "world file not found: " + root["world"].as<std::string>());
    } else {
      try {
        World world = World::load(p.world);
        for (const auto& f : p.features) {
          if (f.kind != "clearance" && f.kind != "contact" && f.kind != "containment") continue;
          for (const auto& e : f.of) {
            const WorldEntity* we = world.find(e);
            if (!we || !we->shape)
              check.add(InputError(f.where, "feature '" + f.name + "' of kind " + f.kind +
                                                " needs a collision shape for '" + e + "' in " +
                                                p.world.filename().string()));
          }
        }
      } catch (const InputErrors& e) {
        check.add_all(e.errors());
      } catch (const InputError& e) {
        check.add(e);
      }
    }
  } else {
    for (const auto& f : p.features)
      if (f.kind == "clearance" || f.kind == "contact" || f.kind == "containment")
        check.add(InputError(f.where,
                             "feature '" + f.name + "' of kind " + f.kind + " needs a world file"));
  }

  // Stages.
  for (const auto& kv : root["stages"]) {
    StageSpec s;
    s.role = kv.first.as<std::string>();
    s.plugin = kv.second["plugin"].as<std::string>();
    s.params = kv.second["params"] ? kv.second["params"] : YAML::Node(YAML::NodeType::Map);
    s.where = location_of(kv.second, file);
    s.params_where = kv.second["params"] ? location_of(kv.second["params"], file) : s.where;
    if (registry) {
      const PluginInfo* info = registry->find(s.plugin);
      const PluginKind want = kind_for_role(s.role);
      if (!info) {
        check.add(kv.second["plugin"], "unknown " + std::string(kind_name(want)) + " plugin '" +
                                           s.plugin + "' (known: " + registry->names_of(want) +
                                           ")");
      } else if (info->kind != want) {
        check.add(kv.second["plugin"], "stage " + s.role + " needs a " + kind_name(want) +
                                           " plugin; '" + s.plugin + "' is a " +
                                           kind_name(info->kind));
      } else {
        check.add_all(
            registry->check_params(s.plugin, s.params, file, "stages." + s.role + ".params"));
      }
    }
    p.stages[s.role] = std::move(s);
  }

  // Learned motions: their plugin and frame, now that the stages are known.
  for (auto& a : p.actions) {
    if (a.motion.empty() || a.motion == "primitive") {
      a.motion.clear();
      continue;
    }
    try {
      set_motion(p, a, a.motion);
    } catch (const InputError& e) {
      check.add(e);
      continue;
    }
    if (registry) {
      const PluginInfo* info = registry->find(a.motion);
      if (!info)
        check.add(InputError(a.motion_where,
                             "action '" + a.name + "': unknown motion_learner plugin '" + a.motion +
                                 "' (known: " + registry->names_of(PluginKind::MotionLearner) +
                                 ")"));
      else if (info->kind != PluginKind::MotionLearner)
        check.add(InputError(a.motion_where, "action '" + a.name + "': motion needs a " +
                                                 "motion_learner plugin; '" + a.motion + "' is a " +
                                                 kind_name(info->kind)));
    }
  }

  // Demonstrations and execution.
  if (const auto& d = root["demonstrations"]) {
    if (d["per_participant"]) p.demos_per_participant = d["per_participant"].as<int>();
  }
  std::set<std::string> checked;
  if (const auto& e = root["execution"]) {
    if (e["tick_hz"]) p.execution.tick_hz = e["tick_hz"].as<double>();
    if (e["max_ticks"]) p.execution.max_ticks = e["max_ticks"].as<int>();
    if (e["rehearse"]) p.execution.rehearse = e["rehearse"].as<bool>();
    for (const auto& s : e["success"]) {
      std::string f = s["feature"].as<std::string>();
      int idx = p.feature_index(f);
      if (idx < 0) {
        check.add(s["feature"], "success check uses unknown feature '" + f + "'");
        continue;
      }
      Range r = parse_range(s["range"]);
      if (r.lo > r.hi) check.add(s["range"], "range has lo > hi");
      p.execution.success.push_back(Condition{idx, r});
      p.execution.success_features.push_back(f);
      checked.insert(f);
    }
    std::set<std::string> guard_names;
    for (const auto& g : e["safety"]) {
      SafetyGuard guard;
      guard.name = g["name"].as<std::string>();
      guard.feature = g["feature"].as<std::string>();
      guard.where = location_of(g, file);
      if (g["description"]) guard.description = g["description"].as<std::string>();
      if (!guard_names.insert(guard.name).second)
        check.add(g["name"], "duplicate safety guard '" + guard.name + "'");
      if (p.feature_index(guard.feature) < 0)
        check.add(g["feature"], "safety guard uses unknown feature '" + guard.feature + "'");
      guard.range = parse_range(g["range"]);
      if (guard.range.lo > guard.range.hi) check.add(g["range"], "range has lo > hi");
      checked.insert(guard.feature);
      p.execution.safety.push_back(std::move(guard));
    }
  }
  for (const auto& f : p.features)
    if (f.use == FeatureUse::Check && !checked.count(f.name))
      check.add(InputError(
          f.where,
          "feature '" + f.name +
              "' has use: check but neither execution.success nor execution.safety refers to it"));

  // Scenarios.
  std::set<std::string> scenario_names;
  for (const auto& s : root["scenarios"]) {
    ScenarioSpec sc;
    sc.name = s["name"].as<std::string>();
    if (s["description"]) sc.description = s["description"].as<std::string>();
    // Assigning a missing node would throw (yaml-cpp's "invalid node").
    if (s["backend"]) sc.backend = s["backend"];
    if (s["teacher"]) sc.teacher = s["teacher"];
    sc.where = location_of(s, file);
    if (!scenario_names.insert(sc.name).second)
      check.add(s["name"], "duplicate scenario '" + sc.name + "'");
    for (const auto& [role, overrides] :
         {std::pair{"backend", sc.backend}, std::pair{"teacher", sc.teacher}}) {
      if (!overrides || overrides.IsNull()) continue;
      const StageSpec* stage = p.stage(role);
      if (!stage) {
        check.add(s[role], std::string("scenario overrides stage ") + role +
                               ", which the pipeline does not declare");
        continue;
      }
      if (registry && registry->find(stage->plugin))
        check.add_all(registry->check_params(stage->plugin, merge_yaml(stage->params, overrides),
                                             file, "scenarios." + sc.name + "." + role));
    }
    p.scenarios.push_back(std::move(sc));
  }

  if (!check.empty()) check.raise();
  return p;
}

int Pipeline::motion_hand() const {
  for (size_t i = 0; i < entities.size(); ++i)
    if (entities[i].hand) return static_cast<int>(i);
  return -1;
}

std::pair<int, int> Pipeline::motion_fingers() const {
  std::vector<int> hand;
  for (size_t i = 0; i < entities.size(); ++i)
    if (entities[i].hand) hand.push_back(static_cast<int>(i));
  if (hand.size() < 3) return {-1, -1};
  return {hand[1], hand[2]};
}

void set_motion(Pipeline& pipeline, ActionSpec& action, const std::string& motion) {
  if (pipeline.motion_hand() < 0)
    throw InputError(action.motion_where, "action '" + action.name +
                                              "': a learned motion moves the hand, and the " +
                                              "pipeline declares no entities.hand");
  std::string frame;
  if (action.params && action.params.IsMap() && action.params["target"] &&
      action.params["target"].IsScalar()) {
    frame = action.params["target"].as<std::string>();
    if (pipeline.entity_index(frame) < 0)
      throw InputError(action.motion_where,
                       "action '" + action.name + "': its learned motion is relative to its " +
                           "target '" + frame +
                           "', which is not among the pipeline's entities (the demonstrations " +
                           "must track it)");
  }
  std::string plugin = motion;
  if (plugin == "learned") {
    const StageSpec* stage = pipeline.stage("motion");
    plugin = stage ? stage->plugin : kDefaultMotionLearner;
  }
  action.motion = plugin;
  action.motion_frame = frame;
}

int use_learned_motions(Pipeline& pipeline, const std::string& motion) {
  int n = 0;
  for (auto& a : pipeline.actions) {
    ActionSpec trial = a;
    try {
      set_motion(pipeline, trial, motion);
    } catch (const InputError&) {
      continue;
    }
    a = std::move(trial);
    ++n;
  }
  return n;
}

std::string bound_name(const std::string& skill, const RoleBinding& binding) {
  std::string out = skill + "(";
  for (std::size_t i = 0; i < binding.size(); ++i)
    out += (i ? "," : "") + binding[i].first + "=" + binding[i].second;
  return out + ")";
}

int Pipeline::entity_index(const std::string& name) const {
  for (size_t i = 0; i < entities.size(); ++i)
    if (entities[i].name == name) return static_cast<int>(i);
  return -1;
}

int Pipeline::feature_index(const std::string& name) const {
  for (size_t i = 0; i < features.size(); ++i)
    if (features[i].name == name) return static_cast<int>(i);
  return -1;
}

int Pipeline::action_index(const std::string& name) const {
  for (size_t i = 0; i < actions.size(); ++i)
    if (actions[i].name == name) return static_cast<int>(i);
  return -1;
}

const StageSpec* Pipeline::stage(const std::string& role) const {
  auto it = stages.find(role);
  return it == stages.end() ? nullptr : &it->second;
}

const ScenarioSpec* Pipeline::scenario(const std::string& name) const {
  for (const auto& s : scenarios)
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<std::string> Pipeline::entity_names() const {
  std::vector<std::string> out;
  for (const auto& e : entities) out.push_back(e.name);
  return out;
}

std::vector<std::string> Pipeline::condition_features() const {
  std::vector<std::string> out;
  for (const auto& f : features)
    if (f.for_conditions()) out.push_back(f.name);
  return out;
}

std::vector<std::string> Pipeline::classifier_features() const {
  std::vector<std::string> out;
  for (const auto& f : features)
    if (f.for_classifier()) out.push_back(f.name);
  return out;
}

fs::path Pipeline::resolve(const std::string& relative) const {
  fs::path r(relative);
  return r.is_absolute() ? r : (dir / r).lexically_normal();
}

YAML::Node merge_yaml(const YAML::Node& base, const YAML::Node& overrides) {
  if (!overrides || overrides.IsNull()) return clone_with_marks(base);
  if (!base || !base.IsMap() || !overrides.IsMap()) return clone_with_marks(overrides);
  YAML::Node out = clone_with_marks(base);
  for (const auto& kv : overrides) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& view = out;
    if (view[key])
      out[key] = merge_yaml(view[key], kv.second);
    else  // keyed by a copy of the override's own key node: an error about it has its place
      out[clone_with_marks(kv.first)] = clone_with_marks(kv.second);
  }
  return out;
}

}  // namespace ilbert
