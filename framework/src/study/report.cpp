// results.md of `eval study`: every figure beside the paper's, the protocol
// and the project's aims (the plots are plots.cpp).
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "report_data.hpp"

namespace ilbert {

using namespace study_report;

namespace {

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string f2(double v) { return fmt("%.2f", v); }
std::string f3(double v) { return fmt("%.3f", v); }
std::string of(int k, int n) { return std::to_string(k) + "/" + std::to_string(n); }

void add_cells(ChangeTable::Cells& sum, const ChangeTable::Cells& c) {
  for (const auto& [action, features] : c)
    for (const auto& [feature, n] : features) sum[action][feature] += n;
}

int cell(const ChangeTable::Cells& c, const std::string& action, const std::string& feature) {
  auto a = c.find(action);
  if (a == c.end()) return 0;
  auto f = a->second.find(feature);
  return f == a->second.end() ? 0 : f->second;
}

int action_total(const ChangeTable::Cells& c, const std::string& action) {
  auto a = c.find(action);
  int n = 0;
  if (a != c.end())
    for (const auto& [feature, k] : a->second) n += k;
  return n;
}

/// Table 4 over the own trees, [first|second]: every kind in its own cells;
/// pre / post sum every kind of range change.
struct Table4 {
  ChangeTable::Cells pre[2], post[2], asked_pre[2], asked_post[2], followed[2], propagated[2],
      propagated_post[2];
  std::map<std::string, int> retries[2];
};

Table4 table4(const StudyResults& r) {
  Table4 t;
  for (const auto& p : r.rows) {
    if (!own_tree(p)) continue;
    int k = 0;
    for (const StudyRunResult* run : {&p.first, &p.second}) {
      const ChangeTable& c = run->table;
      for (const auto* cells : {&c.pre, &c.followed, &c.propagated}) add_cells(t.pre[k], *cells);
      for (const auto* cells : {&c.post, &c.propagated_post}) add_cells(t.post[k], *cells);
      add_cells(t.asked_pre[k], c.pre);
      add_cells(t.asked_post[k], c.post);
      add_cells(t.followed[k], c.followed);
      add_cells(t.propagated[k], c.propagated);
      add_cells(t.propagated_post[k], c.propagated_post);
      for (const auto& [action, n] : c.retries) t.retries[k][action] += n;
      ++k;
    }
  }
  return t;
}

struct Aggregate {
  FrameScoreMeans train, test, decoded;
  int folds = 0, demos = 0, exact_argmax = 0, exact_decoded = 0;
};

std::map<std::string, Aggregate> aggregate(const StudyResults& r, const std::string& cohort) {
  std::map<std::string, Aggregate> out;
  for (const auto& f : r.folds) {  // sorted: sums in the same order in a run and a merge
    if (f.cohort != cohort) continue;
    Aggregate& a = out[f.model];
    for (auto [sum, s] : {std::pair{&a.train, &f.train}, std::pair{&a.test, &f.test},
                          std::pair{&a.decoded, &f.test_decoded}}) {
      sum->accuracy += s->accuracy;
      sum->f1 += s->f1;
      sum->precision += s->precision;
      sum->recall += s->recall;
    }
    ++a.folds;
    a.demos += f.demos;
    a.exact_argmax += f.exact_argmax;
    a.exact_decoded += f.exact_decoded;
  }
  for (auto& [model, a] : out)
    for (FrameScoreMeans* s : {&a.train, &a.test, &a.decoded}) {
      s->accuracy /= a.folds;
      s->f1 /= a.folds;
      s->precision /= a.folds;
      s->recall /= a.folds;
    }
  return out;
}

/// Tables 1 and 2; the paper's two columns only if `paper` (the block's
/// table) has figures.
std::string segmentation_table(const StudyResults& r, const std::string& cohort,
                               const std::map<std::string, std::map<std::string, double>>& paper) {
  const auto agg = aggregate(r, cohort);
  const bool with_paper = !paper.empty();
  std::ostringstream s;
  s << "| model | acc. train | acc. test | F1 train | F1 test | precision | recall | F1 test "
       "decoded | decoder gain (F1) | exact seq. per frame (paper's) | exact seq. decoded |"
    << (with_paper ? " paper acc. test | paper F1 test |" : "")
    << "\n|---|---|---|---|---|---|---|---|---|---|---|" << (with_paper ? "---|---|" : "") << "\n";
  for (const auto& model : r.models) {
    auto it = agg.find(model);
    if (it == agg.end()) continue;
    const Aggregate& a = it->second;
    auto p = paper.find(model);
    auto score = [&](const char* key) {
      if (p == paper.end()) return std::string("-");
      auto v = p->second.find(key);
      return v == p->second.end() ? std::string("-") : f3(v->second);
    };
    s << "| " << model << " | " << f3(a.train.accuracy) << " | " << f3(a.test.accuracy) << " | "
      << f3(a.train.f1) << " | " << f3(a.test.f1) << " | " << f3(a.test.precision) << " | "
      << f3(a.test.recall) << " | " << f3(a.decoded.f1) << " | "
      << fmt("%+.3f", a.decoded.f1 - a.test.f1) << " | " << a.exact_argmax << "/" << a.demos
      << " | " << a.exact_decoded << "/" << a.demos << " |";
    if (with_paper) s << " " << score("acc_test") << " | " << score("f1_test") << " |";
    s << "\n";
  }
  return s.str();
}

std::string yes(bool b) { return b ? "yes" : "no"; }

/// A run: done or not, (pre/post/retries), every kind counted.
std::string run_cell(const StudyRunResult& r) {
  if (!r.ran) return "-";
  return std::string(r.success ? "done" : "FAILED") + " (" + std::to_string(r.pre) + "/" +
         std::to_string(r.post) + "/" + std::to_string(r.retries) + ")";
}

/// A participant's reactivity trials: done or FAILED after the disturbance,
/// "not reached" (the disturbance never happened), "no start handled".
std::string reactivity_cell(const ParticipantResult& p) {
  if (p.reactivity.empty()) return "-";
  std::string out;
  for (const auto& t : p.reactivity) {
    if (!out.empty()) out += ", ";
    out += !t.handled   ? "no start handled"
           : !t.reached ? "not reached"
           : t.done     ? "done"
                        : "FAILED";
  }
  return out;
}

std::vector<std::string> table4_actions(const Table4& t, const StudyReference& ref) {
  std::set<std::string> seen;
  for (int k = 0; k < 2; ++k) {
    for (const auto* c : {&t.pre[k], &t.post[k]})
      for (const auto& [action, f] : *c) seen.insert(action);
    for (const auto& [action, n] : t.retries[k]) seen.insert(action);
  }
  for (const auto& [action, v] : ref.table4) seen.insert(action);
  return {seen.begin(), seen.end()};
}

void aims(std::ostringstream& s, const StudyResults& r, const Figure7& f, const ChangeMeans& own) {
  const int n = static_cast<int>(r.rows.size());
  const int aim_true = scaled_aim(study_aims::kBtTrue, n);
  const int aim_classifier = scaled_aim(study_aims::kBtClassifier, n);
  const int aim_first = scaled_aim(study_aims::kFirstRunOwnTree, n);
  const Trials re = reactivity(r), ext = extension(r);
  const int aim_re = scaled_aim(study_aims::kReactivity, re.ran);
  const int aim_ext = scaled_aim(study_aims::kExtension, ext.ran);
  const double second = own.total(1);
  const StudyReference& ref = r.reference;
  // The paper's column only if the block has the paper's figures.
  auto paper = [&](const std::string& v) {
    return ref.empty() ? std::string() : (v.empty() ? std::string("-") : v) + " | ";
  };
  const auto paper_second = paper_changes(ref, "second_pre", "second_post");
  s << "## The project's aims\n\nOn the paper's protocol (below): *built* needs every action of "
       "the task's action set; each participant's own classifier tree runs; every change "
       "counted.\n\n| aim | measured | aim | "
    << (ref.empty() ? "" : "paper | ") << "met |\n|---|---|---|" << (ref.empty() ? "" : "---|")
    << "---|\n"
    << "| BT built from true labels | " << of(f.bt_true, n) << " | >= " << of(aim_true, n) << " | "
    << paper(paper_count(ref, "bt_true_labels")) << yes(f.bt_true >= aim_true) << " |\n"
    << "| BT built from classifier labels | " << of(f.bt_classifier_built, n)
    << " | >= " << of(aim_classifier, n) << " | " << paper(paper_count(ref, "bt_classifier_labels"))
    << yes(f.bt_classifier_built >= aim_classifier) << " |\n"
    << "| task done in the first run with the participant's own tree | " << of(f.first_own, n)
    << " | >= " << of(aim_first, n) << " | " << paper(paper_count(ref, "first_run_own_tree"))
    << yes(f.first_own >= aim_first) << " |\n"
    << "| second-run changes per participant, every kind (own trees) | "
    << (own.n ? f2(second) : std::string("n/a")) << " | <= " << f2(study_aims::kSecondRunChanges)
    << " | " << paper(paper_second ? f2(*paper_second) : "")
    << yes(own.n && second <= study_aims::kSecondRunChanges) << " |\n";
  if (re.ran)
    s << "| reactivity (Figure 10: done of the trials that reached the disturbance) | "
      << of(re.done, re.ran) << " | >= " << of(aim_re, re.ran) << " | " << paper(ref.reactivity)
      << yes(re.done >= aim_re) << " |\n";
  if (ext.ran)
    s << "| extension to the unseen start (Figure 11 done) | " << of(ext.done, ext.ran)
      << " | >= " << of(aim_ext, ext.ran) << " | " << paper(ref.extension)
      << yes(ext.done >= aim_ext) << " |\n";
  s << "\nBeside them, not the paper's criteria: BT built from classifier labels holding every "
       "*demonstrated* action (lenient) "
    << of(f.bt_classifier_lenient, n) << ", from true labels " << of(f.bt_true_lenient, n)
    << "; the classifier's tree = the true labels' tree " << of(f.bt_classifier_same, n) << ".\n\n";
}

void protocol(std::ostringstream& s, const StudyResults& r) {
  s << "## Protocol\n\n"
    << "- *Built* (§4.3.1-4.3.2): Alg. 1 and Alg. 2 return a tree whose self-simulation reaches G "
       "from every demonstration's start, holding an action node for every action of the "
       "task's action set (";
  for (std::size_t k = 0; k < r.actions.size(); ++k) s << (k ? ", " : "") << r.actions[k];
  s << ") and every demonstrated one; *lenient*: every demonstrated action only.\n"
    << "- The first and second runs execute the participant's own tree, learned from the "
       "classifier's labels, whatever the true labels give; without one, the fallback tree, "
       "learned from demonstrations of `"
    << r.fallback << "` (a person who makes no mistake) drawn for the participant (§4.3.2).\n"
    << "- The robot observes with tracking noise: "
    << (r.robot_observation_noise > 0
            ? "sd " + fmt("%.4g", r.robot_observation_noise) + " m on every position"
        : r.robot_observation_noise == 0 ? std::string("none (0)")
                                         : std::string("the backend's own"))
    << " (the demonstrations carry the demo source's camera-like tracking).\n"
    << "- Every change counts: asked for, followed (widened without a question along a "
       "confirmed action's motion), propagated (widened by Alg. 1's adjacency step after an "
       "answer) and retries (\"no, it did not succeed\": the action run again); the aims are "
       "on the totals.\n"
    << "- Segmentation: the paper's per-frame decision (argmax) first, the segmenter's decoder "
       "beside it; the trees are learned from the study segmenter's labels ("
    << (r.classifier.empty() ? std::string("-") : r.classifier) << ").\n\n";
}

}  // namespace

std::string study_markdown(const StudyResults& r) {
  const int n = static_cast<int>(r.rows.size());
  const Figure7 f = figure7(r);
  const ChangeMeans own = change_means(r, true), all = change_means(r, false);
  const StudyReference& ref = r.reference;
  const bool with_paper = !ref.empty();
  // A paper cell (and its column) only if the block has the paper's figures.
  auto paper = [&](const std::string& v) {
    return with_paper ? " " + (v.empty() ? std::string("-") : v) + " |" : std::string();
  };
  auto blank = [&] { return std::string(with_paper ? " |" : ""); };  // no paper figure here
  auto paper_f2 = [&](const std::optional<double>& v) { return paper(v ? f2(*v) : ""); };
  std::ostringstream s;
  s << "# The paper's study in simulation: " << r.task << "\n\n"
    << n << " simulated participants (seed " << r.seed << ", profile `" << r.profile
    << "`), classifier `" << r.classifier << "` trained leave-one-participant-out";
  if (!r.scenario.empty()) s << ", runs in scenario `" << r.scenario << "`";
  s << ".";
  if (with_paper)
    s << " The paper's values are of its " << ref.participants << " participants (§4.3).";
  else
    s << " The paper reports no figures for this task: no paper column.";
  s << "\n\n"
    << "Written by `ilbert eval study " << r.pipeline << " --participants " << r.participants
    << " --seed " << r.seed;
  if (r.extended_participants > 0) s << " --extended";
  s << " --models ";
  for (std::size_t k = 0; k < r.models.size(); ++k) s << (k ? "," : "") << r.models[k];
  s << "` (or its shards merged by `ilbert eval merge`); the plots are figure7a.svg, "
       "table4.svg and figure10.svg beside it.\n\n";
  aims(s, r, f, own);
  protocol(s, r);

  s << "## Figure 7A: the pipeline per participant\n\n"
    << "| step | measured | beside it |" << (with_paper ? " paper |" : "") << "\n|---|---|---|"
    << (with_paper ? "---|" : "") << "\n"
    << "| segmentation exact (all demonstrations), per frame (the paper's) | "
    << of(f.seg_argmax, n) << " | decoded: " << of(f.seg_decoded, n) << " |"
    << paper(paper_count(ref, "segmentation_exact")) << "\n"
    << "| BT built from classifier labels | " << of(f.bt_classifier_built, n)
    << " | lenient: " << of(f.bt_classifier_lenient, n)
    << "; = the true labels' tree: " << of(f.bt_classifier_same, n) << " |"
    << paper(paper_count(ref, "bt_classifier_labels")) << "\n"
    << "| BT built from true labels | " << of(f.bt_true, n)
    << " | lenient: " << of(f.bt_true_lenient, n) << " |"
    << paper(paper_count(ref, "bt_true_labels")) << "\n"
    << "| task done in the first run, own tree | " << of(f.first_own, n) << " | of " << f.own
    << " own trees |" << paper(paper_count(ref, "first_run_own_tree")) << "\n"
    << "| task done in the first run, fallback tree | " << of(f.first_fallback, n) << " | of "
    << f.fallback << " fallback runs |" << paper(paper_count(ref, "first_run_fallback")) << "\n"
    << "| task done in the first run, every tree | " << of(f.first, n) << " | |"
    << paper(paper_count(ref, "task_done")) << "\n"
    << "| task done after refinement (second run), every tree | " << of(f.second, n) << " | own "
    << "trees: " << of(f.second_own, f.own) << " |" << paper(paper_count(ref, "task_done"))
    << "\n\n";

  s << "Per participant (runs: done, and pre/post/retries changes of every kind; demos exact: "
       "per frame, decoded):\n\n"
    << "| participant | demos exact | BT classifier | BT true labels | tree run | first run | "
       "second run | reactivity | extension |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& p : r.rows) {
    s << "| " << p.id << " | " << p.demos_exact_argmax << ", " << p.demos_exact_decoded << " of "
      << p.demos << " | "
      << (p.bt_classifier         ? std::string("yes, the true labels' tree")
          : p.bt_classifier_built ? "yes; " + p.bt_classifier_reason
                                  : "no: " + p.bt_classifier_reason)
      << " | " << (p.bt_true ? std::string("yes") : "no: " + p.bt_true_reason) << " | "
      << p.model_used << " | " << run_cell(p.first) << " | " << run_cell(p.second) << " | "
      << reactivity_cell(p) << " | " << run_cell(p.extension) << " |\n";
  }

  s << "\n## Table 1: classifiers, leave-one-participant-out, base cohort (" << r.participants
    << " participants)\n\n"
    << "Per-frame scores (the paper's argmax) are means over the folds; beside them the "
       "segmenter's Viterbi decoder (*decoded*); exact seq.: held-out demonstrations whose "
       "action sequence is exactly right, per frame first, decoded beside.\n\n"
    << segmentation_table(r, "base", ref.table1);
  if (r.extended_participants > 0) {
    // Demonstrations of each cohort, from the study's classifier's folds
    // (every model holds out the same demonstrations).
    int base_demos = 0, extended_demos = 0;
    for (const auto& fo : r.folds)
      if (fo.model == r.classifier) (fo.cohort == "base" ? base_demos : extended_demos) += fo.demos;
    const int total = r.participants + r.extended_participants;
    s << "\n## Table 2: extended cohort (" << total << " participants)\n\n"
      << "The base cohort and " << r.extended_participants
      << (r.extended_participants == 1 ? " more participant: " : " more participants: ")
      << extended_demos << " demonstrations (" << extended_demos - base_demos
      << " more than Table 1's " << base_demos << "), leave-one-participant-out over all " << total
      << " (each fold trains on the other " << total - 1 << ").";
    if (!ref.table2_cohort.empty())
      s << " The paper's Table 2 added " << ref.table2_cohort << " to Table 1's data (§4.3.1).";
    s << " The added participants (`study.extended`; participants x demonstrations):\n\n";
    for (const auto& g : r.extended_groups) s << "- " << g << "\n";
    s << "\n" << segmentation_table(r, "extended", ref.table2);
  } else
    s << "\nTable 2 (extended cohort): not run (`eval study --extended` runs it).\n";

  const Table4 t = table4(r);
  s << "\n## Table 4: condition changes, first and second run\n\n"
    << "Over the " << own.n
    << " participants whose own tree ran (the paper excludes the fallback tree's, as here). "
       "Every change counts: pre and post sum the asked-for, followed and propagated range "
       "changes; retries change no range.\n\n"
    << "| per participant | measured first |" << (with_paper ? " paper first |" : "")
    << " measured second |" << (with_paper ? " paper second |" : "") << "\n|---|---|"
    << (with_paper ? "---|---|---|" : "---|") << "\n"
    << "| pre-conditions (every kind) | " << f2(own.pre[0]) << " |"
    << paper_f2(paper_change(ref, "first_pre")) << " " << f2(own.pre[1]) << " |"
    << paper_f2(paper_change(ref, "second_pre")) << "\n"
    << "| of which followed | " << f2(own.followed[0]) << " |" << blank() << " "
    << f2(own.followed[1]) << " |" << blank() << "\n"
    << "| post-conditions (every kind) | " << f2(own.post[0]) << " |"
    << paper_f2(paper_change(ref, "first_post")) << " " << f2(own.post[1]) << " |"
    << paper_f2(paper_change(ref, "second_post")) << "\n"
    << "| of pre and post, propagated | " << f2(own.propagated[0]) << " |" << blank() << " "
    << f2(own.propagated[1]) << " |" << blank() << "\n"
    << "| retries | " << f2(own.retries[0]) << " |" << blank() << " " << f2(own.retries[1]) << " |"
    << blank() << "\n"
    << "| every change | " << f2(own.total(0)) << " |"
    << paper_f2(paper_changes(ref, "first_pre", "first_post")) << " " << f2(own.total(1)) << " |"
    << paper_f2(paper_changes(ref, "second_pre", "second_post")) << "\n"
    << "| all " << all.n << " who ran (fallback included): every change | " << f2(all.total(0))
    << " |" << blank() << " " << f2(all.total(1)) << " |" << blank() << "\n\n";
  s << "| condition | action | feature | first: asked | followed | propagated | second: asked | "
       "followed | propagated |\n|---|---|---|---|---|---|---|---|---|\n";
  static const ChangeTable::Cells kNone;
  for (int side = 0; side < 2; ++side) {
    std::vector<const ChangeTable::Cells*> cols;
    for (int k = 0; k < 2; ++k) {
      cols.push_back(side == 0 ? &t.asked_pre[k] : &t.asked_post[k]);
      cols.push_back(side == 0 ? &t.followed[k] : &kNone);
      cols.push_back(side == 0 ? &t.propagated[k] : &t.propagated_post[k]);
    }
    std::map<std::string, std::set<std::string>> rows;
    for (const auto* c : cols)
      for (const auto& [action, features] : *c)
        for (const auto& [feature, v] : features) rows[action].insert(feature);
    for (const auto& [action, features] : rows)
      for (const auto& feature : features) {
        s << "| " << (side == 0 ? "pre" : "post") << " | " << action << " | " << feature;
        for (const auto* c : cols) s << " | " << cell(*c, action, feature);
        s << " |\n";
      }
  }
  std::set<std::string> retried;
  for (int k = 0; k < 2; ++k)
    for (const auto& [action, v] : t.retries[k]) retried.insert(action);
  auto retries_of = [&](int k, const std::string& action) {
    auto it = t.retries[k].find(action);
    return it == t.retries[k].end() ? 0 : it->second;
  };
  for (const auto& action : retried)
    s << "| retry | " << action << " | | " << retries_of(0, action) << " | | | "
      << retries_of(1, action) << " | | |\n";
  const bool table4_paper = !ref.table4.empty();
  s << "\nPer action, every kind" << (table4_paper ? ", beside the paper's totals" : "")
    << " (first run / second run):\n\n"
    << "| action | pre measured |" << (table4_paper ? " pre paper |" : "") << " post measured |"
    << (table4_paper ? " post paper |" : "") << " retries measured |\n|---|---|---|---|"
    << (table4_paper ? "---|---|" : "") << "\n";
  for (const auto& action : table4_actions(t, ref)) {
    auto it = ref.table4.find(action);
    auto pair = [&](int k) {
      return it == ref.table4.end() || it->second[k] < 0
                 ? std::string("-")
                 : std::to_string(it->second[k]) + " / " + std::to_string(it->second[k + 1]);
    };
    s << "| " << action << " | " << action_total(t.pre[0], action) << " / "
      << action_total(t.pre[1], action) << " |";
    if (table4_paper) s << " " << pair(0) << " |";
    s << " " << action_total(t.post[0], action) << " / " << action_total(t.post[1], action) << " |";
    if (table4_paper) s << " " << pair(2) << " |";
    s << " " << retries_of(0, action) << " / " << retries_of(1, action) << " |\n";
  }

  s << "\n## The simulated users\n\n"
    << "The teacher answers from what a person at the table sees, with each participant's error "
       "model: `"
    << (r.teacher_params.empty() ? std::string("{}") : r.teacher_params)
    << "` over the teacher's stage params (a rate [lo, hi] is drawn per participant). What the "
       "users' slips cost, summed over the participants' runs:\n\n"
    << "| run | questions | info requests | contradictions asked about | answers undone |\n"
    << "|---|---|---|---|---|\n";
  for (int k = 0; k < 3; ++k) {
    int q = 0, info = 0, contra = 0, undone = 0;
    for (const auto& p : r.rows) {
      const StudyRunResult& run = k == 0 ? p.first : k == 1 ? p.second : p.extension;
      q += run.questions;
      info += run.info_requests;
      contra += run.contradictions;
      undone += run.undone;
    }
    s << "| "
      << (k == 0   ? "first"
          : k == 1 ? "second"
                   : "extension")
      << " | " << q << " | " << info << " | " << contra << " | " << undone << " |\n";
  }

  s << "\n## Figure 10: reactivity\n\n";
  if (r.reactivity_scenario.empty()) {
    s << "Not run (the study block names no reactivity scenario).\n";
  } else {
    const Trials re = reactivity(r);
    s << "Scenario `" << r.reactivity_scenario << "`, " << r.reactivity_trials
      << " trial(s) per participant with the refined tree and no teacher, each from a start "
         "state the refined tree does the task from undisturbed (up to "
      << kReactivityDraws << " drawn per trial): such a start for " << of(re.handled, re.trials)
      << " trials, the disturbance reached in " << of(re.ran, re.trials) << ", **"
      << of(re.done, re.ran) << "** of those done.";
    if (!ref.reactivity.empty()) s << " The paper: " << ref.reactivity << ".";
    s << "\n";
  }

  s << "\n## Figure 11: the tree extended to an unseen start state\n\n";
  if (r.extension_scenario.empty()) {
    s << "Not run (the study block names no extension scenario).\n";
  } else {
    const Trials ext = extension(r);
    s << "Scenario `" << r.extension_scenario
      << "`: the refined tree run with the teacher, who demonstrates the missing actions: **"
      << of(ext.done, ext.ran) << "** done, " << ext.grown << " tree(s) extended, "
      << (ext.ran ? f2(static_cast<double>(ext.changes) / ext.ran) : std::string("n/a"))
      << " changes of every kind per participant.";
    if (!ref.extension.empty()) s << " The paper: " << ref.extension << ".";
    s << "\n";
  }
  return s.str();
}

}  // namespace ilbert
