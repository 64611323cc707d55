// The pipeline's `study:` block (docs/results.md).
#include <algorithm>

#include <nlohmann/json.hpp>

#include "ilbert/schema.hpp"
#include "ilbert/study.hpp"

namespace ilbert {

const std::vector<std::string>& table1_models() {
  static const std::vector<std::string> models = {
      "logistic_regression", "perceptron",    "linear_svm", "svm_poly3", "knn",
      "decision_tree",       "random_forest", "mlp"};
  return models;
}

void check_study_models(const StudySpec& spec, const PluginRegistry& registry,
                        const std::string& where) {
  for (const auto& m : spec.models) {
    YAML::Node params = spec.segmenter.params ? YAML::Clone(spec.segmenter.params) : YAML::Node();
    params["classifier"] = m;
    const auto problems = registry.check_params(spec.segmenter.plugin, params, where, "models");
    if (!problems.empty())
      throw InputError(SourceLocation{where}, "model '" + m + "' is not a classifier of " +
                                                  spec.segmenter.plugin + ": " +
                                                  problems.front().what());
  }
}

namespace {

/// `overrides` merged over stages.demos.params, checked as the demonstrator
/// they configure (the fallback's, an extended group's) will see them.
void check_demo_params(const Pipeline& p, const PluginRegistry& registry,
                       const YAML::Node& overrides, const YAML::Node& at, const std::string& file,
                       const std::string& where) {
  const StageSpec* demos = p.stage("demos");
  if (!demos) throw InputError(location_of(at, file), where + ": the pipeline has no stages.demos");
  const YAML::Node own = demos->params ? demos->params : YAML::Node(YAML::NodeType::Map);
  const auto problems =
      registry.check_params(demos->plugin, merge_yaml(own, overrides), file, where);
  if (!problems.empty()) throw problems.front();
}

/// `study.paper`; its keys and types are the schema's.
StudyReference study_reference(const YAML::Node& n) {
  StudyReference r;
  r.participants = n["participants"].as<int>();
  for (const auto& kv : n["figure7a"]) r.figure7a[kv.first.as<std::string>()] = kv.second.as<int>();
  for (const auto& kv : n["changes"])
    r.changes[kv.first.as<std::string>()] = kv.second.as<double>();
  for (const auto& kv : n["table4"]) {
    std::vector<int>& row = r.table4[kv.first.as<std::string>()];
    row.assign(4, -1);  // -1: the paper gives no figure
    int k = 0;
    for (const char* side : {"pre", "post"}) {
      if (const auto v = kv.second[side]) row[k] = v[0].as<int>(), row[k + 1] = v[1].as<int>();
      k += 2;
    }
  }
  auto scores = [](const YAML::Node& t, std::map<std::string, std::map<std::string, double>>& out) {
    for (const auto& model : t)
      for (const auto& kv : model.second)
        out[model.first.as<std::string>()][kv.first.as<std::string>()] = kv.second.as<double>();
  };
  scores(n["table1"], r.table1);
  if (const auto t2 = n["table2"]) {
    scores(t2["models"], r.table2);
    if (t2["cohort"]) r.table2_cohort = t2["cohort"].as<std::string>();
  }
  if (n["reactivity"]) r.reactivity = n["reactivity"].as<std::string>();
  if (n["extension"]) r.extension = n["extension"].as<std::string>();
  return r;
}

}  // namespace

bool StudyReference::operator==(const StudyReference& o) const {
  return participants == o.participants && figure7a == o.figure7a && changes == o.changes &&
         table4 == o.table4 && table1 == o.table1 && table2 == o.table2 &&
         table2_cohort == o.table2_cohort && reactivity == o.reactivity && extension == o.extension;
}

StudySpec study_spec(const Pipeline& p, const PluginRegistry& registry) {
  const std::string file = p.file.string();
  const YAML::Node s = p.root ? p.root["study"] : YAML::Node();
  if (!s)
    throw InputError(SourceLocation{file},
                     "the pipeline has no `study:` block: eval study needs one (its profile, "
                     "segmenter and scenarios; docs/results.md)");
  StudySpec spec;
  // Key names and types are the schema's (checked when the pipeline loaded).
  spec.profile = s["profile"].as<std::string>();
  if (s["teacher"]) spec.teacher = s["teacher"].as<std::string>();
  if (s["demos_per_participant"]) spec.demos_per_participant = s["demos_per_participant"].as<int>();
  auto scenario = [&](const YAML::Node& n) {
    const std::string name = n.as<std::string>();
    if (!p.scenario(name))
      throw InputError(location_of(n, file),
                       "study: '" + name + "' is not a scenario of the pipeline");
    return name;
  };
  if (s["scenario"]) spec.scenario = scenario(s["scenario"]);
  if (const auto r = s["reactivity"]) {
    spec.reactivity_scenario = scenario(r["scenario"]);
    if (r["trials"]) spec.reactivity_trials = r["trials"].as<int>();
  }
  if (const auto e = s["extension"]) spec.extension_scenario = scenario(e["scenario"]);
  if (spec.teacher.empty() && !p.stage("teacher"))
    throw InputError(location_of(s, file),
                     "study: the pipeline has no stages.teacher and the study names no teacher");
  if (!spec.teacher.empty() && !registry.find(spec.teacher))
    throw InputError(location_of(s["teacher"], file),
                     "study: unknown teacher plugin '" + spec.teacher + "'");
  // The study's users: their error model over the teacher's stage params,
  // checked here as the teacher will see them (unknown keys, wrong rates).
  const StageSpec* stage = p.stage("teacher");
  const std::string teacher = spec.teacher.empty() ? stage->plugin : spec.teacher;
  spec.teacher_params =
      s["teacher_params"] ? YAML::Clone(s["teacher_params"]) : YAML::Node(YAML::NodeType::Map);
  const PluginInfo* teacher_info = registry.find(teacher);
  if (teacher_info && !spec.teacher_params["profile"] &&
      nlohmann::json::parse(teacher_info->params_schema)["properties"].contains("profile"))
    spec.teacher_params["profile"] = spec.profile;
  {
    const YAML::Node own =
        stage && stage->plugin == teacher ? stage->params : YAML::Node(YAML::NodeType::Map);
    const auto problems = registry.check_params(teacher, merge_yaml(own, spec.teacher_params), file,
                                                "study.teacher_params");
    if (!problems.empty()) throw problems.front();
  }

  const YAML::Node seg = s["segmenter"];
  spec.segmenter.role = "segmenter";
  spec.segmenter.plugin = seg["plugin"].as<std::string>();
  if (seg["params"]) spec.segmenter.params = seg["params"];
  spec.segmenter.where = location_of(seg, file);
  spec.segmenter.params_where =
      seg["params"] ? location_of(seg["params"], file) : spec.segmenter.where;
  const PluginInfo* info = registry.find(spec.segmenter.plugin);
  if (!info || info->kind != PluginKind::Segmenter)
    throw InputError(location_of(seg["plugin"], file),
                     "study.segmenter: '" + spec.segmenter.plugin +
                         "' is not a segmenter plugin (known: " +
                         registry.names_of(PluginKind::Segmenter) + ")");
  const auto problems = registry.check_params(spec.segmenter.plugin, spec.segmenter.params, file,
                                              "study.segmenter.params");
  if (!problems.empty()) throw problems.front();

  if (const auto m = s["models"])
    for (const auto& v : m) spec.models.push_back(v.as<std::string>());
  else
    spec.models = table1_models();
  if (spec.segmenter.params && spec.segmenter.params["classifier"])
    spec.classifier = spec.segmenter.params["classifier"].as<std::string>();
  else
    spec.classifier = spec.models.front();
  if (std::find(spec.models.begin(), spec.models.end(), spec.classifier) == spec.models.end())
    spec.models.push_back(spec.classifier);  // its folds give Figure 7A's labels
  check_study_models(spec, registry, location_of(s["models"] ? s["models"] : seg, file).str());
  // The task's action set: a tree is built only if it holds every one.
  if (const auto a = s["actions"]) {
    for (const auto& v : a) {
      const std::string name = v.as<std::string>();
      if (p.action_index(name) < 0)
        throw InputError(location_of(v, file),
                         "study.actions: '" + name + "' is not an action of the pipeline");
      spec.actions.push_back(name);
    }
  } else {
    for (const auto& a : p.actions) spec.actions.push_back(a.name);
  }
  // The robot observes through the same kind of tracking as the
  // demonstrations: the backend's observation_noise, if it has that param.
  {
    const StageSpec* backend = p.stage("backend");
    const PluginInfo* info = backend ? registry.find(backend->plugin) : nullptr;
    const bool has_noise =
        info &&
        nlohmann::json::parse(info->params_schema)["properties"].contains("observation_noise");
    if (const auto n = s["robot_observation_noise"]) {
      if (!has_noise)
        throw InputError(location_of(n, file),
                         "study.robot_observation_noise: the backend '" +
                             (backend ? backend->plugin : std::string("(none)")) +
                             "' has no observation_noise param");
      spec.robot_observation_noise = n.as<double>();
    } else if (has_noise) {
      spec.robot_observation_noise = kDefaultRobotObservationNoise;
    }
  }
  // The fallback tree's demonstrator: the study's profile unless named, the
  // demo source's params with the block's over them, checked as it will see them.
  spec.fallback_profile = spec.profile;
  spec.fallback_demo_params = YAML::Node(YAML::NodeType::Map);
  if (const auto fb = s["fallback"]) {
    if (fb["profile"]) spec.fallback_profile = fb["profile"].as<std::string>();
    if (fb["demo_params"]) spec.fallback_demo_params = YAML::Clone(fb["demo_params"]);
    check_demo_params(p, registry, spec.fallback_demo_params, fb, file, "study.fallback");
  }
  if (const auto ref = s["paper"]) spec.reference = study_reference(ref);
  // Table 2's added participants: each group's demo params checked as its
  // demonstrators will see them.
  if (const auto ext = s["extended"]) {
    for (std::size_t g = 0; g < ext.size(); ++g) {
      const YAML::Node n = ext[g];
      const std::string where = "study.extended[" + std::to_string(g) + "]";
      ExtendedGroup group;
      group.where = location_of(n, file);
      group.description = n["description"].as<std::string>();
      group.participants = n["participants"].as<int>();
      if (n["demos_per_participant"])
        group.demos_per_participant = n["demos_per_participant"].as<int>();
      if (n["profile"]) group.profile = n["profile"].as<std::string>();
      group.demo_params =
          n["demo_params"] ? YAML::Clone(n["demo_params"]) : YAML::Node(YAML::NodeType::Map);
      check_demo_params(p, registry, group.demo_params, n, file, where);
      spec.extended.push_back(std::move(group));
    }
  }
  if (p.classifier_features().empty())
    throw InputError(location_of(s, file),
                     "study: the pipeline declares no classifier features (`use: classifier` or "
                     "`both`) for the study's segmenter");
  return spec;
}

std::pair<int, int> shard_range(int n, int shard, int shards) {
  // Balanced ranges: the first n % shards ranges hold one participant more.
  const int base = n / shards, extra = n % shards;
  const int k = shard - 1;
  const int first = k * base + std::min(k, extra);
  return {first, first + base + (k < extra ? 1 : 0)};
}

}  // namespace ilbert
