// results.json of `eval study`: written by a run, read back by `eval merge`.
#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "ilbert/study.hpp"

namespace ilbert {

using nlohmann::json;

namespace {

constexpr int kResultsVersion = 4;  // 2: the users' error model and slips; 3: every change
                                    // counted, the strict built, the robot's noise; 4: the
                                    // paper's figures from the study block, reactivity trials
                                    // with their start and disturbance, Table 2's groups

json cells_json(const ChangeTable::Cells& c) {
  json j = json::object();
  for (const auto& [action, features] : c)
    for (const auto& [feature, n] : features) j[action][feature] = n;
  return j;
}

ChangeTable::Cells cells_from(const json& j) {
  ChangeTable::Cells c;
  for (const auto& [action, features] : j.items())
    for (const auto& [feature, n] : features.items()) c[action][feature] = n.get<int>();
  return c;
}

json table_json(const ChangeTable& t) {
  return {{"pre", cells_json(t.pre)},
          {"post", cells_json(t.post)},
          {"followed", cells_json(t.followed)},
          {"propagated", cells_json(t.propagated)},
          {"propagated_post", cells_json(t.propagated_post)},
          {"retries", t.retries},
          {"pre_total", t.pre_total},
          {"post_total", t.post_total},
          {"followed_total", t.followed_total},
          {"propagated_total", t.propagated_total},
          {"retries_total", t.retries_total}};
}

ChangeTable table_from(const json& j) {
  ChangeTable t;
  t.pre = cells_from(j.at("pre"));
  t.post = cells_from(j.at("post"));
  t.followed = cells_from(j.at("followed"));
  t.propagated = cells_from(j.at("propagated"));
  t.propagated_post = cells_from(j.at("propagated_post"));
  t.retries = j.at("retries").get<std::map<std::string, int>>();
  t.pre_total = j.at("pre_total").get<int>();
  t.post_total = j.at("post_total").get<int>();
  t.followed_total = j.at("followed_total").get<int>();
  t.propagated_total = j.at("propagated_total").get<int>();
  t.retries_total = j.at("retries_total").get<int>();
  return t;
}

json run_json(const StudyRunResult& r) {
  return {{"ran", r.ran},
          {"success", r.success},
          {"start_seed", r.start_seed},
          {"pre", r.pre},
          {"post", r.post},
          {"followed", r.followed},
          {"propagated", r.propagated},
          {"retries", r.retries},
          {"questions", r.questions},
          {"grown", r.grown},
          {"undone", r.undone},
          {"contradictions", r.contradictions},
          {"info_requests", r.info_requests},
          {"failure", r.failure},
          {"changes", table_json(r.table)}};
}

StudyRunResult run_from(const json& j) {
  StudyRunResult r;
  r.ran = j.at("ran").get<bool>();
  r.success = j.at("success").get<bool>();
  r.start_seed = j.at("start_seed").get<std::uint64_t>();
  r.pre = j.at("pre").get<int>();
  r.post = j.at("post").get<int>();
  r.followed = j.at("followed").get<int>();
  r.propagated = j.at("propagated").get<int>();
  r.retries = j.at("retries").get<int>();
  r.questions = j.at("questions").get<int>();
  r.grown = j.at("grown").get<int>();
  r.undone = j.at("undone").get<int>();
  r.contradictions = j.at("contradictions").get<int>();
  r.info_requests = j.at("info_requests").get<int>();
  r.failure = j.at("failure").get<std::string>();
  r.table = table_from(j.at("changes"));
  return r;
}

json scores_json(const FrameScoreMeans& s) {
  return {{"accuracy", s.accuracy}, {"f1", s.f1}, {"precision", s.precision}, {"recall", s.recall}};
}

FrameScoreMeans scores_from(const json& j) {
  return {j.at("accuracy").get<double>(), j.at("f1").get<double>(), j.at("precision").get<double>(),
          j.at("recall").get<double>()};
}

json reference_json(const StudyReference& r) {
  json t4 = json::object();
  for (const auto& [action, v] : r.table4) t4[action] = v;
  return {{"participants", r.participants},
          {"figure7a", r.figure7a},
          {"changes", r.changes},
          {"table4", t4},
          {"table1", r.table1},
          {"table2", r.table2},
          {"table2_cohort", r.table2_cohort},
          {"reactivity", r.reactivity},
          {"extension", r.extension}};
}

StudyReference reference_from(const json& j) {
  using Scores = std::map<std::string, std::map<std::string, double>>;
  StudyReference r;
  r.participants = j.at("participants").get<int>();
  r.figure7a = j.at("figure7a").get<std::map<std::string, int>>();
  r.changes = j.at("changes").get<std::map<std::string, double>>();
  r.table4 = j.at("table4").get<std::map<std::string, std::vector<int>>>();
  r.table1 = j.at("table1").get<Scores>();
  r.table2 = j.at("table2").get<Scores>();
  r.table2_cohort = j.at("table2_cohort").get<std::string>();
  r.reactivity = j.at("reactivity").get<std::string>();
  r.extension = j.at("extension").get<std::string>();
  return r;
}

/// Everything but the rows, folds and shard: what shards of one study share.
json config_json(const StudyResults& r) {
  return {{"pipeline", r.pipeline},
          {"task", r.task},
          {"seed", r.seed},
          {"participants", r.participants},
          {"extended_participants", r.extended_participants},
          {"extended_groups", r.extended_groups},
          {"profile", r.profile},
          {"teacher_params", r.teacher_params},
          {"actions", r.actions},
          {"robot_observation_noise", r.robot_observation_noise},
          {"fallback", r.fallback},
          {"classifier", r.classifier},
          {"models", r.models},
          {"scenario", r.scenario},
          {"reactivity_scenario", r.reactivity_scenario},
          {"reactivity_trials", r.reactivity_trials},
          {"extension_scenario", r.extension_scenario},
          {"paper", reference_json(r.reference)}};
}

int model_rank(const StudyResults& r, const std::string& model) {
  return static_cast<int>(std::find(r.models.begin(), r.models.end(), model) - r.models.begin());
}

}  // namespace

void StudyResults::sort() {
  std::sort(rows.begin(), rows.end(), [](const ParticipantResult& a, const ParticipantResult& b) {
    return a.index < b.index;
  });
  std::sort(folds.begin(), folds.end(),
            [this](const SegmentationFold& a, const SegmentationFold& b) {
              const int ca = a.cohort == "base" ? 0 : 1, cb = b.cohort == "base" ? 0 : 1;
              if (ca != cb) return ca < cb;
              const int ma = model_rank(*this, a.model), mb = model_rank(*this, b.model);
              if (ma != mb) return ma < mb;
              return a.participant < b.participant;
            });
}

std::string study_results_json(const StudyResults& r) {
  json j = config_json(r);
  j["ilbert_study_results"] = kResultsVersion;
  j["shard"] = r.shard;
  j["shards"] = r.shards;
  json rows = json::array();
  for (const auto& p : r.rows) {
    json reactivity = json::array();
    for (const auto& t : p.reactivity)
      reactivity.push_back({{"start_seed", t.start_seed},
                            {"draws", t.draws},
                            {"handled", t.handled},
                            {"reached", t.reached},
                            {"done", t.done}});
    rows.push_back({{"index", p.index},
                    {"id", p.id},
                    {"demos", p.demos},
                    {"demos_exact", p.demos_exact},
                    {"demos_exact_argmax", p.demos_exact_argmax},
                    {"demos_exact_decoded", p.demos_exact_decoded},
                    {"bt_true", p.bt_true},
                    {"bt_true_lenient", p.bt_true_lenient},
                    {"bt_true_reason", p.bt_true_reason},
                    {"bt_classifier_built", p.bt_classifier_built},
                    {"bt_classifier_lenient", p.bt_classifier_lenient},
                    {"bt_classifier", p.bt_classifier},
                    {"bt_classifier_reason", p.bt_classifier_reason},
                    {"model_used", p.model_used},
                    {"first", run_json(p.first)},
                    {"second", run_json(p.second)},
                    {"reactivity", reactivity},
                    {"extension", run_json(p.extension)}});
  }
  j["participants_results"] = rows;
  json folds = json::array();
  for (const auto& f : r.folds)
    folds.push_back({{"cohort", f.cohort},
                     {"model", f.model},
                     {"participant", f.participant},
                     {"train", scores_json(f.train)},
                     {"test", scores_json(f.test)},
                     {"test_decoded", scores_json(f.test_decoded)},
                     {"demos", f.demos},
                     {"exact_argmax", f.exact_argmax},
                     {"exact_decoded", f.exact_decoded}});
  j["segmentation_folds"] = folds;
  return j.dump(1) + "\n";
}

StudyResults parse_study_results(const std::string& text, const std::string& file) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw InputError(SourceLocation{file}, "not JSON: an `eval study` results.json expected");
  if (!j.contains("ilbert_study_results") || j["ilbert_study_results"] != kResultsVersion)
    throw InputError(SourceLocation{file}, "not an `eval study` results.json of version " +
                                               std::to_string(kResultsVersion));
  try {
    StudyResults r;
    r.pipeline = j.at("pipeline").get<std::string>();
    r.task = j.at("task").get<std::string>();
    r.seed = j.at("seed").get<std::uint64_t>();
    r.participants = j.at("participants").get<int>();
    r.extended_participants = j.at("extended_participants").get<int>();
    r.extended_groups = j.at("extended_groups").get<std::vector<std::string>>();
    r.profile = j.at("profile").get<std::string>();
    r.teacher_params = j.at("teacher_params").get<std::string>();
    r.actions = j.at("actions").get<std::vector<std::string>>();
    r.robot_observation_noise = j.at("robot_observation_noise").get<double>();
    r.fallback = j.at("fallback").get<std::string>();
    r.classifier = j.at("classifier").get<std::string>();
    r.models = j.at("models").get<std::vector<std::string>>();
    r.scenario = j.at("scenario").get<std::string>();
    r.reactivity_scenario = j.at("reactivity_scenario").get<std::string>();
    r.reactivity_trials = j.at("reactivity_trials").get<int>();
    r.extension_scenario = j.at("extension_scenario").get<std::string>();
    r.reference = reference_from(j.at("paper"));
    r.shard = j.at("shard").get<int>();
    r.shards = j.at("shards").get<int>();
    for (const auto& p : j.at("participants_results")) {
      ParticipantResult row;
      row.index = p.at("index").get<int>();
      row.id = p.at("id").get<std::string>();
      row.demos = p.at("demos").get<int>();
      row.demos_exact = p.at("demos_exact").get<int>();
      row.demos_exact_argmax = p.at("demos_exact_argmax").get<int>();
      row.demos_exact_decoded = p.at("demos_exact_decoded").get<int>();
      row.bt_true = p.at("bt_true").get<bool>();
      row.bt_true_lenient = p.at("bt_true_lenient").get<bool>();
      row.bt_true_reason = p.at("bt_true_reason").get<std::string>();
      row.bt_classifier_built = p.at("bt_classifier_built").get<bool>();
      row.bt_classifier_lenient = p.at("bt_classifier_lenient").get<bool>();
      row.bt_classifier = p.at("bt_classifier").get<bool>();
      row.bt_classifier_reason = p.at("bt_classifier_reason").get<std::string>();
      row.model_used = p.at("model_used").get<std::string>();
      row.first = run_from(p.at("first"));
      row.second = run_from(p.at("second"));
      for (const auto& t : p.at("reactivity")) {
        ReactivityTrial trial;
        trial.start_seed = t.at("start_seed").get<std::uint64_t>();
        trial.draws = t.at("draws").get<int>();
        trial.handled = t.at("handled").get<bool>();
        trial.reached = t.at("reached").get<bool>();
        trial.done = t.at("done").get<bool>();
        row.reactivity.push_back(trial);
      }
      row.extension = run_from(p.at("extension"));
      r.rows.push_back(std::move(row));
    }
    for (const auto& f : j.at("segmentation_folds")) {
      SegmentationFold fold;
      fold.cohort = f.at("cohort").get<std::string>();
      fold.model = f.at("model").get<std::string>();
      fold.participant = f.at("participant").get<int>();
      fold.train = scores_from(f.at("train"));
      fold.test = scores_from(f.at("test"));
      fold.test_decoded = scores_from(f.at("test_decoded"));
      fold.demos = f.at("demos").get<int>();
      fold.exact_argmax = f.at("exact_argmax").get<int>();
      fold.exact_decoded = f.at("exact_decoded").get<int>();
      r.folds.push_back(fold);
    }
    return r;
  } catch (const json::exception& e) {
    throw InputError(SourceLocation{file}, std::string("malformed results.json: ") + e.what());
  }
}

StudyResults merge_study_results(std::vector<StudyResults> parts,
                                 const std::vector<std::string>& files) {
  if (parts.empty()) throw InputError("eval merge: no results to merge");
  StudyResults out = parts.front();
  out.rows.clear();
  out.folds.clear();
  out.shard = out.shards = 1;
  const json config = config_json(out);
  std::set<int> rows;
  std::set<std::tuple<std::string, std::string, int>> folds;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const std::string& file = k < files.size() ? files[k] : "results.json";
    if (config_json(parts[k]) != config)
      throw InputError(SourceLocation{file},
                       "a shard of another study (task, seed, cohort, profile, users, models "
                       "or scenarios differ from " +
                           (files.empty() ? std::string("the first") : files.front()) + ")");
    for (auto& p : parts[k].rows) {
      if (!rows.insert(p.index).second)
        throw InputError(SourceLocation{file},
                         "participant " + p.id + " is also in another shard (overlapping shards)");
      out.rows.push_back(std::move(p));
    }
    for (auto& f : parts[k].folds) {
      if (!folds.insert({f.cohort, f.model, f.participant}).second)
        throw InputError(SourceLocation{file},
                         "fold " + f.cohort + "/" + f.model + "/participant " +
                             std::to_string(f.participant + 1) + " is also in another shard");
      out.folds.push_back(std::move(f));
    }
  }
  for (int i = 0; i < out.participants; ++i)
    if (!rows.count(i))
      throw InputError("eval merge: participant " + std::to_string(i + 1) + " of " +
                       std::to_string(out.participants) + " is in no shard (a shard is missing)");
  const std::size_t want =
      out.models.size() *
      static_cast<std::size_t>(
          out.participants +
          (out.extended_participants > 0 ? out.participants + out.extended_participants : 0));
  if (folds.size() != want)
    throw InputError("eval merge: " + std::to_string(folds.size()) +
                     " segmentation folds, the study has " + std::to_string(want) +
                     " (a shard is missing)");
  out.sort();
  return out;
}

}  // namespace ilbert
