// The learned model folder: conditions.yaml, motions.yaml, bt.xml, bt.dot, bt.svg.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "ilbert/bt_export.hpp"
#include "ilbert/files.hpp"
#include "ilbert/schema.hpp"
#include "ilbert/session.hpp"

namespace ilbert {

namespace fs = std::filesystem;

namespace {

void emit_set(YAML::Emitter& y, const ConditionSet& set, const std::vector<std::string>& features) {
  y << YAML::BeginMap;
  for (const auto& c : set) {
    y << YAML::Key << features.at(c.feature) << YAML::Value << YAML::Flow << YAML::BeginSeq
      << format_double(c.range.lo) << format_double(c.range.hi) << YAML::EndSeq;
  }
  y << YAML::EndMap;
}

double parse_bound(const YAML::Node& n, const std::string& file) {
  const std::string s = n.as<std::string>();
  if (s == "-inf" || s == "-.inf") return -std::numeric_limits<double>::infinity();
  if (s == "inf" || s == ".inf") return std::numeric_limits<double>::infinity();
  try {
    size_t used = 0;
    double v = std::stod(s, &used);
    if (used == s.size()) return v;
  } catch (...) {
  }
  throw InputError(location_of(n, file), "'" + s + "' is not a number");
}

ConditionSet parse_set(const YAML::Node& n, const std::vector<std::string>& features,
                       const std::string& file) {
  ConditionSet set;
  if (!n || n.IsNull()) return set;
  if (!n.IsMap()) throw InputError(location_of(n, file), "expected a map of feature: [lo, hi]");
  for (const auto& kv : n) {
    const std::string f = kv.first.as<std::string>();
    auto it = std::find(features.begin(), features.end(), f);
    if (it == features.end())
      throw InputError(location_of(kv.first, file), "unknown feature '" + f + "'");
    if (!kv.second.IsSequence() || kv.second.size() != 2)
      throw InputError(location_of(kv.second, file), "expected [lo, hi]");
    Range r{parse_bound(kv.second[0], file), parse_bound(kv.second[1], file)};
    if (!(r.lo <= r.hi)) throw InputError(location_of(kv.second, file), "range has lo > hi");
    set.push_back(Condition{static_cast<int>(it - features.begin()), r});
  }
  return set;
}

std::vector<std::string> action_names(const TaskModel& m) {
  std::vector<std::string> names;
  for (const auto& a : m.actions) names.push_back(a.name);
  return names;
}

/// FNV-1a of conditions.yaml's text: bt.xml carries it, so a tree beside
/// conditions it was not built with (a kill while learn rewrote the folder)
/// is found, not run.
std::string content_hash(std::string_view text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

constexpr std::string_view kStamp = "<!-- ilbert revision ";

/// bt.xml without its revision comment, and that comment ("" if none).
std::pair<std::string, std::string> split_stamp(const std::string& xml) {
  const size_t at = xml.find(kStamp);
  if (at == std::string::npos || at > 256) return {xml, ""};
  const size_t end = xml.find('\n', at);
  const size_t cut = end == std::string::npos ? xml.size() : end + 1;
  return {xml.substr(0, at) + xml.substr(cut), xml.substr(at, cut - at)};
}

}  // namespace

namespace {

std::string conditions_text(const LearnedModel& m) {
  const auto& features = m.model.features;
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "ilbert_model" << YAML::Value << kModelVersion;
  y << YAML::Key << "task" << YAML::Value << m.task;
  y << YAML::Key << "revision" << YAML::Value << m.revision;
  y << YAML::Key << "features" << YAML::Value << YAML::Flow << features;
  y << YAML::Key << "actions" << YAML::Value << YAML::BeginSeq;
  for (const auto& a : m.model.actions) {
    y << YAML::BeginMap << YAML::Key << "name" << YAML::Value << a.name;
    y << YAML::Key << "pre" << YAML::Value;
    emit_set(y, a.pre, features);
    y << YAML::Key << "post" << YAML::Value;
    emit_set(y, a.post, features);
    if (a.demonstrated_s > 0)
      y << YAML::Key << "demonstrated_s" << YAML::Value << format_double(a.demonstrated_s);
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "starts" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : m.model.starts) emit_set(y, s, features);
  y << YAML::EndSeq;
  y << YAML::Key << "goal" << YAML::Value;
  emit_set(y, m.model.goal, features);
  y << YAML::Key << "sequences" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : m.model.sequences) y << YAML::Flow << s;
  y << YAML::EndSeq;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

std::string motions_text(const LearnedModel& m) {
  YAML::Node root;
  root["ilbert_motions"] = kMotionsVersion;
  root["task"] = m.task;
  root["revision"] = m.revision;
  YAML::Node list(YAML::NodeType::Sequence);
  for (const auto& mo : m.motions) {
    YAML::Node n;
    n["name"] = mo.name;
    n["plugin"] = mo.plugin;
    n["segments"] = mo.segments;
    if (!mo.held.empty()) n["held"] = mo.held;
    if (!mo.follows.empty()) n["follows"] = mo.follows;
    n["params"] = mo.params;
    list.push_back(n);
  }
  root["motions"] = list;
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << root;
  return std::string(y.c_str()) + "\n";
}

std::vector<LearnedMotion> load_motions(const fs::path& mf, const LearnedModel& m,
                                        const Pipeline& pipeline) {
  const std::string file = mf.string();
  const YAML::Node root = load_yaml_file(mf);
  std::vector<LearnedMotion> out;
  try {
    if (!root.IsMap() || !root["ilbert_motions"])
      throw InputError(SourceLocation{file, 1, 1},
                       "not ilbert motions (no 'ilbert_motions:' version key)");
    const int version = root["ilbert_motions"].as<int>();
    if (version != kMotionsVersion)
      throw InputError(location_of(root["ilbert_motions"], file),
                       "motions format version " + std::to_string(version) +
                           " (this ilbert reads " + std::to_string(kMotionsVersion) + ")");
    if (!root["task"] || root["task"].as<std::string>() != m.task)
      throw InputError(location_of(root["task"] ? root["task"] : root, file),
                       "motions of another task than conditions.yaml's");
    for (const auto& n : root["motions"]) {
      LearnedMotion mo;
      mo.name = n["name"].as<std::string>();
      mo.plugin = n["plugin"].as<std::string>();
      mo.segments = n["segments"].as<int>();
      if (n["held"]) mo.held = n["held"].as<std::string>();
      if (n["follows"]) mo.follows = n["follows"].as<std::string>();
      mo.params = n["params"];
      bool known = false;
      for (const auto& a : pipeline.actions) known = known || a.motion_key() == mo.name;
      if (!known)
        throw InputError(
            location_of(n["name"], file),
            "motion of '" + mo.name + "', which is no action or skill of the pipeline");
      // `held:` and `follows:` name an entity, or a role of the skill.
      const auto check_entity = [&](const char* key, const std::string& name,
                                    const std::string& what) {
        if (name.empty()) return;
        bool resolves = pipeline.entity_index(name) >= 0;
        for (const auto& a : pipeline.actions)
          for (const auto& [role, entity] : a.binding)
            resolves = resolves || (a.motion_key() == mo.name && "{" + role + "}" == name);
        if (!resolves)
          throw InputError(location_of(n[key], file),
                           "motion of '" + mo.name + "' " + what + " '" + name +
                               "', which is no entity of the pipeline nor a role of the skill");
      };
      check_entity("held", mo.held, "moves");
      check_entity("follows", mo.follows, "follows");
      if (!mo.params || mo.segments < 1)
        throw InputError(location_of(n, file),
                         "motion of '" + mo.name + "' has no params or no segments");
      out.push_back(std::move(mo));
    }
  } catch (const YAML::Exception& e) {
    throw InputError(SourceLocation{file, e.mark.line + 1, e.mark.column + 1},
                     "malformed motions: " + e.msg);
  }
  return out;
}

void create_model_dir(const fs::path& dir) {
  check_write_target(dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw InputError(SourceLocation{dir.string()},
                     "cannot create the model folder: " + ec.message());
}

}  // namespace

void save_conditions(const LearnedModel& m, const fs::path& dir) {
  create_model_dir(dir);
  write_file_atomic(dir / "conditions.yaml", conditions_text(m));
}

void save_model(const LearnedModel& m, const fs::path& dir) {
  create_model_dir(dir);
  const auto& features = m.model.features;
  const auto names = action_names(m.model);
  // bt.xml last: a folder whose bt.xml is new holds conditions of the same change.
  const std::string conditions = conditions_text(m);
  // motions.yaml first: a folder whose conditions are new has their motions.
  std::error_code ec;
  if (!m.motions.empty())
    write_file_atomic(dir / "motions.yaml", motions_text(m));
  else if (fs::exists(dir / "motions.yaml", ec))
    fs::remove(dir / "motions.yaml", ec);  // another model's: this one moves by its primitives
  write_file_atomic(dir / "conditions.yaml", conditions);
  write_file_atomic(dir / "bt.dot", to_dot(m.tree, features, names));
  write_file_atomic(dir / "bt.svg", to_svg(m.tree, features, names));
  // The revision comment lets a reader tell a bt.xml older than conditions.yaml
  // (a crash between the two renames) and replay history.jsonl onto both.
  std::vector<RootGuard> guards;
  for (const auto& g : m.safety) guards.push_back({g.name, g.feature, g.range, g.description});
  // The action nodes that follow a learned motion carry its reference.
  std::map<std::string, std::string> motion_refs;
  for (const auto& a : names)
    for (const auto& mo : m.motions)
      if (a == mo.name || a.rfind(mo.name + "(", 0) == 0) motion_refs[a] = mo.name;
  std::string xml = to_btcpp_xml(m.tree, features, names, guards, motion_refs);
  // The tree's own hash tells a bt.xml edited elsewhere (Groot2, a BT.CPP
  // application, a text editor) from the one written here: tree_import_hash.
  const std::string stamp = std::string(kStamp) + std::to_string(m.revision) + " conditions " +
                            content_hash(conditions) + " tree " + content_hash(xml) + " -->\n";
  const size_t decl = xml.rfind("?>", 64);
  xml.insert(decl == std::string::npos ? 0 : xml.find('\n', decl) + 1, stamp);
  write_file_atomic(dir / "bt.xml", xml);
}

LearnedModel load_model(const fs::path& dir, const Pipeline& pipeline) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(SourceLocation{dir.string()}, "not a model folder");
  const fs::path cf = dir / "conditions.yaml";
  const std::string file = cf.string();
  YAML::Node root = load_yaml_file(cf);
  if (!root.IsMap() || !root["ilbert_model"])
    throw InputError(SourceLocation{file, 1, 1},
                     "not an ilbert model (no 'ilbert_model:' version key)");
  LearnedModel m;
  try {
    const int version = root["ilbert_model"].as<int>();
    if (version != kModelVersion)
      throw InputError(location_of(root["ilbert_model"], file),
                       "model format version " + std::to_string(version) + " (this ilbert reads " +
                           std::to_string(kModelVersion) + ")");
    m.task = root["task"].as<std::string>();
    if (m.task != pipeline.task)
      throw InputError(
          location_of(root["task"], file),
          "model learned for task '" + m.task + "', the pipeline is '" + pipeline.task + "'");
    if (root["revision"]) m.revision = root["revision"].as<long>();
    m.model.features = root["features"].as<std::vector<std::string>>();
    if (m.model.features != pipeline.condition_features())
      throw InputError(location_of(root["features"], file),
                       "model learned on other features than the pipeline's condition features");
    for (const auto& a : root["actions"]) {
      ActionModel am;
      am.name = a["name"].as<std::string>();
      if (pipeline.action_index(am.name) < 0)
        throw InputError(location_of(a["name"], file),
                         "action '" + am.name + "' is not in the pipeline");
      am.pre = parse_set(a["pre"], m.model.features, file);
      am.post = parse_set(a["post"], m.model.features, file);
      if (a["demonstrated_s"]) {
        am.demonstrated_s = a["demonstrated_s"].as<double>();
        if (!(am.demonstrated_s >= 0 && am.demonstrated_s <= 1e6))
          throw InputError(location_of(a["demonstrated_s"], file),
                           "demonstrated_s must be a duration from 0 to 1e6 s");
      }
      m.model.actions.push_back(std::move(am));
    }
    for (const auto& s : root["starts"])
      m.model.starts.push_back(parse_set(s, m.model.features, file));
    m.model.goal = parse_set(root["goal"], m.model.features, file);
    for (const auto& s : root["sequences"])
      m.model.sequences.push_back(s.as<std::vector<std::string>>());
  } catch (const YAML::BadConversion& e) {  // yaml-cpp says only "bad conversion"
    throw InputError(SourceLocation{file, e.mark.line + 1, e.mark.column + 1},
                     "malformed model: a value of the wrong type here (a number, a name or a "
                     "list of them was expected)");
  } catch (const YAML::Exception& e) {
    throw InputError(SourceLocation{file, e.mark.line + 1, e.mark.column + 1},
                     "malformed model: " + e.msg);
  }
  const fs::path xf = dir / "bt.xml";
  const std::string xml = read_file(xf);
  // One unit: a tree of the same revision must have been built from these
  // very conditions, and a tree is never newer than its conditions (older
  // is a crash between the two renames, which the history replays).
  if (const size_t at = xml.find(kStamp); at != std::string::npos && at < 256) {
    long tree_rev = -1;
    char hash[17] = {};
    if (std::sscanf(xml.c_str() + at + kStamp.size(), "%ld conditions %16[0-9a-f]", &tree_rev,
                    hash) == 2 &&
        (tree_rev > m.revision || (tree_rev == m.revision && hash != content_hash(read_file(cf)))))
      throw InputError(
          SourceLocation{
              xf.string(), 1 + static_cast<int>(std::count(xml.begin(), xml.begin() + at, '\n')),
              static_cast<int>(
                  at - (xml.rfind('\n', at) == std::string::npos ? 0 : xml.rfind('\n', at) + 1)) +
                  1},
          "the revision comment belongs to other conditions than " + file + " (tree revision " +
              std::to_string(tree_rev) + ", conditions revision " + std::to_string(m.revision) +
              "): a mixed model folder, learn it again or restore both files");
  }
  m.tree = from_btcpp_xml(xml, xf.string());
  std::vector<std::string> names;
  for (const auto& a : m.model.actions) names.push_back(a.name);
  bind_names(m.tree, m.model.features, names, xf.string());
  m.safety = pipeline.execution.safety;  // bt.xml's root guards are the pipeline's, re-exported
  if (fs::exists(dir / "motions.yaml", ec))
    m.motions = load_motions(dir / "motions.yaml", m, pipeline);
  return m;
}

std::string tree_import_hash(const fs::path& dir) {
  const std::string text = read_file(dir / "bt.xml");
  const auto [body, stamp] = split_stamp(text);
  const size_t at = stamp.find(" tree ");
  if (stamp.empty()) return content_hash(text);  // no comment: not written by save_model
  if (at == std::string::npos) return "";        // written before trees carried their hash: unknown
  const std::string written = stamp.substr(at + 6, 16);
  const std::string now = content_hash(body);
  return written == now ? "" : content_hash(text);
}

long tree_revision(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir / "bt.xml", ec)) return -1;
  const std::string text = read_file(dir / "bt.xml");
  const size_t at = text.find(kStamp);
  if (at == std::string::npos || at > 256) return -1;
  try {
    return std::stol(text.substr(at + kStamp.size(), 20));
  } catch (...) {
    return -1;
  }
}

}  // namespace ilbert
