// The model folder with its append-only history (history.jsonl).
#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "core/fault.hpp"
#include "ilbert/bt_export.hpp"
#include "ilbert/files.hpp"
#include "ilbert/folder_lock.hpp"
#include "ilbert/json_depth.hpp"
#include "ilbert/refinement.hpp"

namespace ilbert {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

json range_json(const Range& r) { return json::array({format_double(r.lo), format_double(r.hi)}); }

Range range_from(const json& j) {
  auto num = [](const json& v) {
    if (v.is_number()) return v.get<double>();
    const std::string s = v.get<std::string>();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
    // The whole text a finite number, or the record is refused by name (not
    // "stod", the parser's word).
    std::size_t used = 0;
    double x = std::nan("");
    try {
      x = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size() || !std::isfinite(x))
      throw std::invalid_argument("range bound '" + s + "' is not a number");
    return x;
  };
  const Range r{num(j.at(0)), num(j.at(1))};
  if (std::isnan(r.lo) || std::isnan(r.hi) || r.lo > r.hi)
    throw std::invalid_argument("range [" + j.at(0).dump() + ", " + j.at(1).dump() +
                                "] is not ordered (lo <= hi)");
  return r;
}

json set_json(const ConditionSet& set, const std::vector<std::string>& features) {
  json o = json::object();
  for (const auto& c : set) o[features.at(c.feature)] = range_json(c.range);
  return o;
}

ConditionSet set_from(const json& j, const std::vector<std::string>& features) {
  ConditionSet set;
  for (const auto& [name, r] : j.items()) {
    auto it = std::find(features.begin(), features.end(), name);
    if (it == features.end()) throw InputError("history names unknown feature '" + name + "'");
    set.push_back(Condition{static_cast<int>(it - features.begin()), range_from(r)});
  }
  // JSON objects come back in key order; conditions live in feature order.
  std::sort(set.begin(), set.end(),
            [](const Condition& a, const Condition& b) { return a.feature < b.feature; });
  return set;
}

json to_json(const RefinementRecord& r, const std::vector<std::string>& features) {
  json j{{"revision", r.revision},
         {"failure", r.failure},
         {"action", r.action},
         {"failed_feature", r.failed_feature},
         {"resolution", r.resolution},
         {"scenario", r.scenario},
         {"seed", r.seed},
         {"tick", r.tick}};
  json dialogue = json::array();
  for (const auto& [q, a] : r.dialogue) dialogue.push_back({{"question", q}, {"answer", a}});
  j["dialogue"] = dialogue;
  json values = json::object();
  for (size_t i = 0; i < r.feature_names.size() && i < r.feature_values.size(); ++i)
    values[r.feature_names[i]] =
        std::isnan(r.feature_values[i]) ? json(nullptr) : json(r.feature_values[i]);
  j["features"] = values;
  json changes = json::array();
  for (const auto& c : r.changes)
    changes.push_back({{"action", c.action},
                       {"side", c.side},
                       {"feature", c.feature},
                       {"old", range_json(c.before)},
                       {"new", range_json(c.after)}});
  j["changes"] = changes;
  if (!r.added_actions.empty() || !r.tree_after_xml.empty()) {
    json added = json::array();
    for (const auto& a : r.added_actions)
      added.push_back({{"name", a.name},
                       {"pre", set_json(a.pre, features)},
                       {"post", set_json(a.post, features)}});
    j["added_actions"] = added;
    j["added_sequences"] = r.added_sequences;
    json starts = json::array();
    for (const auto& s : r.added_starts) starts.push_back(set_json(s, features));
    j["added_starts"] = starts;
    j["tree_before"] = r.tree_before_xml;
    j["tree_after"] = r.tree_after_xml;
  }
  if (!r.motions_before.empty() || !r.motions_after.empty()) {
    // The plugins' params as YAML text: their format is theirs.
    auto motions_json = [](const std::vector<LearnedMotion>& list) {
      json out = json::array();
      for (const auto& m : list) {
        YAML::Emitter y;
        y.SetDoublePrecision(17);
        y << YAML::Flow << m.params;
        out.push_back({{"name", m.name},
                       {"plugin", m.plugin},
                       {"segments", m.segments},
                       {"held", m.held},
                       {"follows", m.follows},
                       {"params", std::string(y.c_str())}});
      }
      return out;
    };
    j["motions_before"] = motions_json(r.motions_before);
    j["motions_after"] = motions_json(r.motions_after);
  }
  if (r.undoes >= 0) j["undoes"] = r.undoes;
  if (!r.file_hash.empty()) j["file_hash"] = r.file_hash;
  return j;
}

RefinementRecord from_json(const json& j, const std::vector<std::string>& features) {
  RefinementRecord r;
  r.revision = j.at("revision").get<long>();
  r.failure = j.at("failure").get<std::string>();
  r.action = j.value("action", "");
  r.failed_feature = j.value("failed_feature", "");
  r.resolution = j.value("resolution", "");
  r.scenario = j.value("scenario", "");
  r.seed = j.value("seed", std::uint64_t{0});
  r.tick = j.value("tick", 0L);
  for (const auto& d : j.value("dialogue", json::array()))
    r.dialogue.emplace_back(d.at("question").get<std::string>(), d.at("answer").get<std::string>());
  const json features_seen = j.value("features", json::object());  // items() must not outlive it
  for (const auto& [name, v] : features_seen.items()) {
    r.feature_names.push_back(name);
    r.feature_values.push_back(v.is_null() ? std::nan("") : v.get<double>());
  }
  if (r.revision < 1)
    throw std::invalid_argument("revision " + std::to_string(r.revision) +
                                " is not a revision (1, 2, ...)");
  for (const auto& c : j.at("changes")) {
    const std::string side = c.at("side").get<std::string>();
    if (side != "pre" && side != "post" && side != "goal")
      throw std::invalid_argument("change side '" + side + "' is not pre, post or goal");
    r.changes.push_back(RangeChange{
        c.at("action").get<std::string>(), c.at("side").get<std::string>(),
        c.at("feature").get<std::string>(), range_from(c.at("old")), range_from(c.at("new"))});
  }
  for (const auto& a : j.value("added_actions", json::array()))
    r.added_actions.push_back(ActionModel{a.at("name").get<std::string>(),
                                          set_from(a.at("pre"), features),
                                          set_from(a.at("post"), features)});
  r.added_sequences = j.value("added_sequences", std::vector<std::vector<std::string>>{});
  for (const auto& s : j.value("added_starts", json::array()))
    r.added_starts.push_back(set_from(s, features));
  r.tree_before_xml = j.value("tree_before", "");
  r.tree_after_xml = j.value("tree_after", "");
  auto motions_from = [](const json& list) {
    std::vector<LearnedMotion> out;
    for (const auto& m : list)
      out.push_back(LearnedMotion{m.at("name").get<std::string>(),
                                  m.at("plugin").get<std::string>(), m.at("segments").get<int>(),
                                  m.value("held", ""), m.value("follows", ""),
                                  YAML::Load(m.at("params").get<std::string>())});
    return out;
  };
  r.motions_before = motions_from(j.value("motions_before", json::array()));
  r.motions_after = motions_from(j.value("motions_after", json::array()));
  r.undoes = j.value("undoes", -1L);
  r.file_hash = j.value("file_hash", "");
  return r;
}

Range* range_of(TaskModel& m, const RangeChange& c) {
  auto it = std::find(m.features.begin(), m.features.end(), c.feature);
  if (it == m.features.end()) throw InputError("history names unknown feature '" + c.feature + "'");
  const int f = static_cast<int>(it - m.features.begin());
  ConditionSet* set = nullptr;
  if (c.side == "goal") {
    set = &m.goal;
  } else {
    ActionModel* a = m.find_action(c.action);
    if (!a) throw InputError("history names unknown action '" + c.action + "'");
    set = c.side == "pre" ? &a->pre : &a->post;
  }
  Condition* cond = find_condition(*set, f);
  if (!cond) {
    set->push_back(Condition{f, c.before});
    cond = &set->back();
  }
  return &cond->range;
}

/// The range a change names as the model has it now, or null (no such
/// action, feature or condition); unlike range_of it adds nothing.
const Range* current_range(const TaskModel& m, const RangeChange& c) {
  auto it = std::find(m.features.begin(), m.features.end(), c.feature);
  if (it == m.features.end()) return nullptr;
  const ActionModel* a = c.side == "goal" ? nullptr : m.find_action(c.action);
  if (c.side != "goal" && !a) return nullptr;
  const ConditionSet& set = c.side == "goal" ? m.goal : c.side == "pre" ? a->pre : a->post;
  const Condition* cond = find_condition(set, static_cast<int>(it - m.features.begin()));
  return cond ? &cond->range : nullptr;
}

std::vector<std::string> action_names(const TaskModel& m) {
  std::vector<std::string> n;
  for (const auto& a : m.actions) n.push_back(a.name);
  return n;
}

/// The lines of history.jsonl (`text`). A torn last record (no newline at
/// its end, or not JSON: a crash before its fsync returned, so never
/// confirmed) is cut off the file, its bytes kept in history.jsonl.torn, when
/// this process holds the folder's lock or can take it now; then the next
/// append starts on a clean line. Held by another process: left as it is and
/// not returned if it has no newline.
std::vector<std::string> history_lines(const fs::path& dir, const std::string& text) {
  std::vector<std::string> lines;
  std::size_t at = 0, last_start = 0;
  while (at < text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    lines.push_back(text.substr(at, end - at));
    if (end > at) last_start = at;
    at = end + 1;
  }
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  if (lines.empty()) return lines;
  const bool no_newline = text.back() != '\n';
  const std::string last = lines.back();
  if (json_depth(last) > 32) return lines;  // refused by the reader, not cut off
  const bool not_json = !json::accept(last);
  if (!no_newline && !not_json) return lines;
  const fs::path hist = dir / "history.jsonl";
  const std::size_t keep = last_start;
  std::optional<FolderLock> lock;
  if (!FolderLock::held_here(dir)) {
    try {
      lock.emplace(dir, false);
    } catch (const InputError&) {  // another process has the folder: read only
      if (no_newline) lines.pop_back();
      return lines;
    }
  }
  append_line_durable(dir / "history.jsonl.torn", last);
  std::error_code ec;
  fs::resize_file(hist, keep, ec);
  if (ec)
    throw EnvironmentError(SourceLocation{hist.string()},
                           "cannot cut off the torn last record: " + ec.message());
  if (const int fd = ::open(hist.c_str(), O_WRONLY | O_CLOEXEC); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  spdlog::warn(
      "{}:{}: cut off a torn last record (never confirmed); its bytes are in history.jsonl.torn",
      hist.string(), lines.size());
  lines.pop_back();
  return lines;
}

}  // namespace

bool adapt_range(Range& r, double v, double epsilon, const Range& domain) {
  // A value the feature cannot take (a pose 25 m away on a table a metre
  // wide, which the backend did not catch) widens nothing.
  if (std::isnan(v) || !domain.contains(v)) return false;
  // Alg. 3: c- = (1 - eps) v, c+ = (1 + eps) v; written as v -/+ eps |v| so a
  // negative value (a signed height difference) is included too.
  const double margin = epsilon * std::abs(v);
  if (r.lo > v) {
    r.lo = std::max(v - margin, std::min(domain.lo, v));
    return true;
  }
  if (r.hi < v) {
    r.hi = std::min(v + margin, std::max(domain.hi, v));
    return true;
  }
  return false;
}

void sync_tree_ranges(BehaviorTree& tree, const TaskModel& model) {
  const auto contexts = classify_conditions(tree);
  for (NodeId id : tree.preorder()) {
    BtNode& n = tree.node(id);
    if (n.kind != NodeKind::RangeCondition) continue;
    const ConditionContext& ctx = contexts[id];
    const bool of_action = ctx.action >= 0 && ctx.action < static_cast<int>(model.actions.size());
    if (ctx.role == ConditionRole::Goal) {
      if (const Condition* c = find_condition(model.goal, n.condition.feature))
        n.condition.range = c->range;
    } else if (ctx.role == ConditionRole::Post && of_action) {
      if (const Condition* c = find_condition(model.actions[ctx.action].post, n.condition.feature))
        n.condition.range = c->range;
    } else if (ctx.role == ConditionRole::Pre && of_action) {
      // The planner's guard, not the bare pre range: on a feature the action
      // changes the guard admits its post range too (guard_range).
      const ActionModel& a = model.actions[ctx.action];
      if (const Condition* c = find_condition(a.pre, n.condition.feature))
        n.condition.range = guard_range(a, *c);
    }
  }
  // What an achiever keeps for the guard it serves (a pre-condition of the
  // achiever on a feature it does not change) is checked with that guard's
  // range (the planner's make_subtree): it follows the guard's refinement.
  const auto parents = tree.parents();
  for (NodeId id : tree.preorder()) {
    BtNode& n = tree.node(id);
    const ConditionContext& ctx = contexts[id];
    if (n.kind != NodeKind::RangeCondition || ctx.role != ConditionRole::Post || ctx.action < 0 ||
        ctx.action >= static_cast<int>(model.actions.size()) ||
        find_condition(model.actions[ctx.action].post, n.condition.feature))
      continue;
    for (NodeId p = parents[id]; p >= 0; p = parents[p]) {
      const BtNode& s = tree.node(p);
      if (s.kind != NodeKind::Sequence || s.children.size() < 2) continue;
      const BtNode& guard = tree.node(s.children.back());
      if (guard.kind != NodeKind::ReactiveSequence || guard.children.empty() ||
          tree.node(guard.children.back()).kind != NodeKind::Action)
        continue;
      for (NodeId k : guard.children) {
        const BtNode& g = tree.node(k);
        if (g.kind == NodeKind::RangeCondition && g.condition.feature == n.condition.feature)
          n.condition.range = g.condition.range;
      }
      break;
    }
  }
}

void apply_record(LearnedModel& m, const RefinementRecord& r) {
  if (!r.tree_after_xml.empty()) {
    for (const auto& a : r.added_actions)
      if (!m.model.find_action(a.name)) m.model.actions.push_back(a);
    // An undo of a grow removes what the grow added.
    if (r.failure == "undo")
      for (const auto& a : r.added_actions) {
        auto it = std::find_if(m.model.actions.begin(), m.model.actions.end(),
                               [&](const ActionModel& x) { return x.name == a.name; });
        if (it != m.model.actions.end()) m.model.actions.erase(it);
      }
    if (r.failure != "undo") {
      for (const auto& s : r.added_sequences) m.model.sequences.push_back(s);
      for (const auto& s : r.added_starts) m.model.starts.push_back(s);
    } else {
      for (size_t i = 0; i < r.added_sequences.size() && !m.model.sequences.empty(); ++i)
        m.model.sequences.pop_back();
      for (size_t i = 0; i < r.added_starts.size() && !m.model.starts.empty(); ++i)
        m.model.starts.pop_back();
    }
    m.tree = from_btcpp_xml(r.tree_after_xml, "history.jsonl");
    bind_names(m.tree, m.model.features, action_names(m.model), "history.jsonl");
  }
  for (const auto& c : r.changes) *range_of(m.model, c) = c.after;
  sync_tree_ranges(m.tree, m.model);
  for (const auto& before : r.motions_before) {
    const bool kept = std::any_of(r.motions_after.begin(), r.motions_after.end(),
                                  [&](const LearnedMotion& a) { return a.name == before.name; });
    if (!kept)
      m.motions.erase(std::remove_if(m.motions.begin(), m.motions.end(),
                                     [&](const LearnedMotion& x) { return x.name == before.name; }),
                      m.motions.end());
  }
  for (const auto& after : r.motions_after) {
    auto it = std::find_if(m.motions.begin(), m.motions.end(),
                           [&](const LearnedMotion& x) { return x.name == after.name; });
    if (it != m.motions.end())
      *it = after;
    else
      m.motions.push_back(after);
  }
  m.revision = r.revision;
}

void ChangeTable::add(const RangeChange& c, Kind kind) {
  // Table 4 lists the goal among the pre-condition rows.
  const std::string action = c.side == "goal" ? std::string("goal") : c.action;
  const bool is_post = c.side == "post";
  switch (kind) {
    case Kind::Followed:
      ++followed[action][c.feature];
      ++followed_total;
      break;
    case Kind::Propagated:
      ++(is_post ? propagated_post : propagated)[action][c.feature];
      ++propagated_total;
      break;
    case Kind::Asked:
      ++(is_post ? post : pre)[action][c.feature];
      break;
  }
  ++(is_post ? post_total : pre_total);
}

void ChangeTable::add_retry(const std::string& action) {
  ++retries[action];
  ++retries_total;
}

ModelStore ModelStore::open(const fs::path& dir, const Pipeline& pipeline) {
  ModelStore s;
  s.dir_ = dir;
  sweep_stale_temporaries(dir);
  s.model_ = load_model(dir, pipeline);
  // conditions.yaml is renamed into place before bt.xml: after a crash
  // between the two, bt.xml is one revision behind. Replaying from the older
  // one is safe because every record sets absolute values.
  const long tree_rev = tree_revision(dir);
  const long base = tree_rev >= 0 ? std::min(tree_rev, s.model_.revision) : s.model_.revision;
  const fs::path hist = dir / "history.jsonl";
  std::error_code ec;
  if (fs::exists(hist, ec) || fs::is_symlink(hist, ec)) {
    require_regular_file(hist);
    std::vector<std::string> lines = history_lines(dir, read_file(hist));
    int lineno = 0;
    for (size_t i = 0; i < lines.size(); ++i) {
      ++lineno;
      if (lines[i].empty()) continue;
      if (json_depth(lines[i]) > 32)
        throw InputError(SourceLocation{hist.string(), lineno},
                         "history line nested deeper than 32 levels");
      json j;
      try {
        j = json::parse(lines[i]);
      } catch (const json::parse_error&) {
        if (i + 1 == lines.size()) {  // torn, and another process holds the folder
          spdlog::warn("{}:{}: ignoring a truncated last history line", hist.string(), lineno);
          break;
        }
        throw InputError(SourceLocation{hist.string(), lineno}, "history line is not JSON");
      } catch (const json::exception& e) {  // complete, but e.g. a number out of range
        throw InputError(SourceLocation{hist.string(), lineno},
                         std::string("bad history line: ") + e.what());
      }
      RefinementRecord r;
      try {
        r = from_json(j, s.model_.model.features);
      } catch (const std::exception& e) {
        throw InputError(SourceLocation{hist.string(), lineno},
                         std::string("bad history entry: ") + e.what());
      }
      try {
        if (r.revision > base) apply_record(s.model_, r);
      } catch (const InputError& e) {
        // At this history line; a tree in the record reports its own XML line.
        throw InputError(
            SourceLocation{hist.string(), lineno},
            e.where().line > 0
                ? "the record's tree, line " + std::to_string(e.where().line) + ": " + e.message()
                : e.message());
      }
      s.history_.push_back(std::move(r));
    }
  }
  // A bt.xml ilbert did not write (issue 19): its tree is what runs and is
  // refined from here; the first commit records where it came from.
  if (const std::string hash = tree_import_hash(dir); !hash.empty()) {
    RefinementRecord r;
    r.failure = "imported";
    r.resolution = "imported";
    r.file_hash = hash;
    r.tree_after_xml =
        to_btcpp_xml(s.model_.tree, s.model_.model.features, action_names(s.model_.model));
    s.pending_import_ = std::move(r);
  }
  return s;
}

void ModelStore::write_files() { save_model(model_, dir_); }

void ModelStore::commit(RefinementRecord record) {
  if (pending_import_) {
    RefinementRecord imported = std::move(*pending_import_);
    pending_import_.reset();
    append(std::move(imported));
  }
  append(std::move(record));
  write_files();
}

void ModelStore::append(RefinementRecord record) {
  record.revision = model_.revision + 1;
  model_.revision = record.revision;
  // The history line is the confirmation: flushed before anything else.
  append_line_durable(dir_ / "history.jsonl", to_json(record, model_.model.features).dump());
  fault_point("commit");
  history_.push_back(std::move(record));
}

bool ModelStore::undo_last() {
  std::set<long> undone;
  for (const auto& r : history_)
    if (r.failure == "undo") undone.insert(r.undoes);
  for (auto it = history_.rbegin(); it != history_.rend(); ++it)
    if (it->failure != "undo" && it->failure != "imported" && !undone.count(it->revision))
      return undo(it->revision);
  return false;
}

bool ModelStore::undo(long revision) {
  std::set<long> undone;
  for (const auto& r : history_)
    if (r.failure == "undo") undone.insert(r.undoes);
  auto it = std::find_if(history_.begin(), history_.end(),
                         [&](const RefinementRecord& r) { return r.revision == revision; });
  // An imported record (the tree came from outside) is not a change to take back.
  if (it == history_.end() || it->failure == "undo" || it->failure == "imported" ||
      undone.count(revision))
    return false;
  bool latest = true;  // no later change stands
  for (auto later = it + 1; later != history_.end(); ++later)
    latest = latest && (later->failure == "undo" || undone.count(later->revision) > 0);
  // A grow replaced the tree: only the latest one can be taken back.
  if (!it->tree_after_xml.empty() && !latest) return false;
  RefinementRecord u;
  u.failure = "undo";
  u.resolution = "undo";
  u.undoes = it->revision;
  u.action = it->action;
  // A range a later change moved on stays where that change put it (and one
  // of an action a later undo took out goes with it).
  for (const auto& c : it->changes) {
    const Range* now = current_range(model_.model, c);
    if (now && *now == c.after)
      u.changes.push_back(RangeChange{c.action, c.side, c.feature, c.after, c.before});
  }
  if (!it->tree_after_xml.empty()) {
    u.added_actions = it->added_actions;
    u.added_sequences = it->added_sequences;
    u.added_starts = it->added_starts;
    u.tree_after_xml = it->tree_before_xml;
    u.tree_before_xml = it->tree_after_xml;
  }
  u.motions_before = it->motions_after;
  u.motions_after = it->motions_before;
  RefinementRecord copy = u;
  copy.revision = model_.revision + 1;
  apply_record(model_, copy);
  model_.revision -= 1;  // commit assigns it
  commit(std::move(u));
  return true;
}

}  // namespace ilbert
