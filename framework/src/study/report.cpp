// results.md and the SVG plots of `eval study`, each figure beside the paper's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "ilbert/study.hpp"
#include "paper_figures.hpp"

namespace ilbert {

namespace {

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string f2(double v) { return fmt("%.2f", v); }
std::string f3(double v) { return fmt("%.3f", v); }

template <class F>
int count(const StudyResults& r, F pred) {
  return static_cast<int>(std::count_if(r.rows.begin(), r.rows.end(), pred));
}

bool learned(const ParticipantResult& p) {
  return p.model_used == "classifier" || p.model_used == "true";
}

/// Table 4's means: over the participants who ran a learned tree (the paper
/// excludes the fallback tree's runs), or over all who ran.
struct ChangeMeans {
  int n = 0;
  double first_pre = 0, first_post = 0, second_pre = 0, second_post = 0;
};

ChangeMeans change_means(const StudyResults& r, bool learned_only) {
  ChangeMeans m;
  for (const auto& p : r.rows) {
    if (!p.first.ran || (learned_only && !learned(p))) continue;
    ++m.n;
    m.first_pre += p.first.pre;
    m.first_post += p.first.post;
    m.second_pre += p.second.pre;
    m.second_post += p.second.post;
  }
  if (m.n) {
    m.first_pre /= m.n;
    m.first_post /= m.n;
    m.second_pre /= m.n;
    m.second_post /= m.n;
  }
  return m;
}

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

/// Table 4 over the learned trees: [pre|post] [first|second], asked + followed.
struct Table4 {
  ChangeTable::Cells pre[2], post[2], followed[2];
};

Table4 table4(const StudyResults& r) {
  Table4 t;
  for (const auto& p : r.rows) {
    if (!learned(p)) continue;
    int k = 0;
    for (const StudyRunResult* run : {&p.first, &p.second}) {
      add_cells(t.pre[k], run->table.pre);
      add_cells(t.pre[k], run->table.followed);  // followed changes widen pre-conditions
      add_cells(t.post[k], run->table.post);
      add_cells(t.followed[k], run->table.followed);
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

std::string segmentation_table(const StudyResults& r, const std::string& cohort,
                               const std::map<std::string, std::vector<double>>& paper) {
  const auto agg = aggregate(r, cohort);
  std::ostringstream s;
  s << "| model | acc. train | acc. test | F1 train | F1 test | precision | recall | F1 test "
       "decoded | decoder gain (F1) | exact seq. argmax | exact seq. decoded | paper acc. test | "
       "paper F1 test |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& model : r.models) {
    auto it = agg.find(model);
    if (it == agg.end()) continue;
    const Aggregate& a = it->second;
    auto p = paper.find(model);
    s << "| " << model << " | " << f3(a.train.accuracy) << " | " << f3(a.test.accuracy) << " | "
      << f3(a.train.f1) << " | " << f3(a.test.f1) << " | " << f3(a.test.precision) << " | "
      << f3(a.test.recall) << " | " << f3(a.decoded.f1) << " | "
      << fmt("%+.3f", a.decoded.f1 - a.test.f1) << " | " << a.exact_argmax << "/" << a.demos
      << " | " << a.exact_decoded << "/" << a.demos << " | "
      << (p == paper.end() ? "-" : f3(p->second[1])) << " | "
      << (p == paper.end() ? "-" : f3(p->second[3])) << " |\n";
  }
  return s.str();
}

std::string yes(bool b) { return b ? "yes" : "no"; }

std::string run_cell(const StudyRunResult& r) {
  if (!r.ran) return "-";
  return std::string(r.success ? "done" : "FAILED") + " (" + std::to_string(r.pre) + "/" +
         std::to_string(r.post) + ")";
}

// --- SVG -------------------------------------------------------------------

struct Series {
  std::string name, colour;
  std::vector<double> values;  // per category; NaN = no bar
};

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

/// Grouped vertical bars: one group per category, one bar per series.
std::string bar_chart(const std::string& title, const std::string& y_label,
                      const std::vector<std::string>& categories, const std::vector<Series>& series,
                      double y_max = 0) {
  for (const auto& s : series)
    for (double v : s.values)
      if (std::isfinite(v)) y_max = std::max(y_max, v);
  if (y_max <= 0) y_max = 1;
  const int group = 26 * static_cast<int>(series.size()) + 30, left = 60, top = 50, plot_h = 260;
  const int width = left + group * static_cast<int>(categories.size()) + 170;
  const int height = top + plot_h + 150;
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << left << "\" y=\"22\" font-size=\"14\">" << escape(title) << "</text>\n";
  const int base = top + plot_h;
  for (int k = 0; k <= 4; ++k) {  // grid and y axis labels
    const double v = y_max * k / 4;
    const int y = base - static_cast<int>(plot_h * k / 4.0);
    s << "<line x1=\"" << left << "\" y1=\"" << y << "\" x2=\""
      << left + group * static_cast<int>(categories.size()) << "\" y2=\"" << y
      << "\" stroke=\"#ddd\"/>\n<text x=\"" << left - 6 << "\" y=\"" << y + 4
      << "\" text-anchor=\"end\">" << fmt(y_max >= 10 ? "%.0f" : "%.2f", v) << "</text>\n";
  }
  s << "<text x=\"14\" y=\"" << top + plot_h / 2 << "\" transform=\"rotate(-90 14 "
    << top + plot_h / 2 << ")\" text-anchor=\"middle\">" << escape(y_label) << "</text>\n";
  for (std::size_t c = 0; c < categories.size(); ++c) {
    const int x0 = left + group * static_cast<int>(c) + 15;
    for (std::size_t k = 0; k < series.size(); ++k) {
      const double v = series[k].values[c];
      if (!std::isfinite(v)) continue;
      const int h = static_cast<int>(plot_h * v / y_max);
      const int x = x0 + 26 * static_cast<int>(k);
      s << "<rect x=\"" << x << "\" y=\"" << base - h << "\" width=\"22\" height=\"" << h
        << "\" fill=\"" << series[k].colour << "\"/>\n<text x=\"" << x + 11 << "\" y=\""
        << base - h - 3 << "\" text-anchor=\"middle\" font-size=\"9\">"
        << fmt(v == std::floor(v) ? "%.0f" : "%.2f", v) << "</text>\n";
    }
    const int lx = x0 + 13 * static_cast<int>(series.size()), ly = base + 12;
    s << "<text x=\"" << lx << "\" y=\"" << ly << "\" text-anchor=\"end\" transform=\"rotate(-35 "
      << lx << " " << ly << ")\">" << escape(categories[c]) << "</text>\n";
  }
  s << "<line x1=\"" << left << "\" y1=\"" << base << "\" x2=\""
    << left + group * static_cast<int>(categories.size()) << "\" y2=\"" << base
    << "\" stroke=\"black\"/>\n";
  const int lx = left + group * static_cast<int>(categories.size()) + 15;
  for (std::size_t k = 0; k < series.size(); ++k) {
    const int y = top + 18 * static_cast<int>(k);
    s << "<rect x=\"" << lx << "\" y=\"" << y << "\" width=\"12\" height=\"12\" fill=\""
      << series[k].colour << "\"/>\n<text x=\"" << lx + 18 << "\" y=\"" << y + 10 << "\">"
      << escape(series[k].name) << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

const char* kMeasured = "#3465a4";
const char* kPaper = "#bbbbbb";

struct Figure7 {
  int seg, bt_classifier_built, bt_classifier, bt_true, first, second;
};

Figure7 figure7(const StudyResults& r) {
  return {count(r, [](const auto& p) { return p.segmentation_exact(); }),
          count(r, [](const auto& p) { return p.bt_classifier_built; }),
          count(r, [](const auto& p) { return p.bt_classifier; }),
          count(r, [](const auto& p) { return p.bt_true; }),
          count(r, [](const auto& p) { return p.first.success; }),
          count(r, [](const auto& p) { return p.first.success && p.second.success; })};
}

std::vector<std::string> table4_actions(const Table4& t) {
  std::set<std::string> seen;
  for (int k = 0; k < 2; ++k)
    for (const auto* c : {&t.pre[k], &t.post[k]})
      for (const auto& [action, f] : *c) seen.insert(action);
  for (const auto& [action, v] : paper::kTable4Pre) seen.insert(action);
  return {seen.begin(), seen.end()};
}

}  // namespace

std::string study_markdown(const StudyResults& r) {
  const int n = static_cast<int>(r.rows.size());
  const Figure7 f = figure7(r);
  const ChangeMeans learned_means = change_means(r, true), all_means = change_means(r, false);
  std::ostringstream s;
  s << "# The paper's study in simulation: " << r.task << "\n\n"
    << n << " simulated participants (seed " << r.seed << ", profile `" << r.profile
    << "`), classifier `" << r.classifier << "` trained leave-one-participant-out";
  if (!r.scenario.empty()) s << ", runs in scenario `" << r.scenario << "`";
  s << ". The paper's values are of its 20 participants (§4.3).\n\n"
    << "Written by `ilbert eval study " << r.pipeline << " --participants " << r.participants
    << " --seed " << r.seed;
  if (r.extended_participants > 0) s << " --extended " << r.extended_participants;
  s << " --models ";
  for (std::size_t k = 0; k < r.models.size(); ++k) s << (k ? "," : "") << r.models[k];
  s << "` (or its shards merged by `ilbert eval merge`); the plots are figure7a.svg, "
       "table4.svg and figure10.svg beside it.\n\n";

  // The project's aims (issue 13).
  const double scale = n / static_cast<double>(paper::kMainParticipants);
  const int aim_true = static_cast<int>(std::ceil(paper::kAimBtTrue * scale));
  const int aim_classifier = static_cast<int>(std::ceil(paper::kAimBtClassifier * scale));
  const double second = learned_means.second_pre + learned_means.second_post;
  s << "## The project's aims\n\n| aim | measured | aim | paper | met |\n|---|---|---|---|---|\n"
    << "| BT built from true labels | " << f.bt_true << "/" << n << " | >= " << aim_true << "/" << n
    << " | " << paper::kBtTrueLabels << "/20 | " << yes(f.bt_true >= aim_true) << " |\n"
    << "| BT built from classifier labels | " << f.bt_classifier_built << "/" << n
    << " | >= " << aim_classifier << "/" << n << " | " << paper::kBtClassifierLabels << "/20 | "
    << yes(f.bt_classifier_built >= aim_classifier) << " |\n"
    << "| BT from classifier labels = the tree from the true labels | " << f.bt_classifier << "/"
    << n << " | >= " << aim_classifier << "/" << n << " | | "
    << yes(f.bt_classifier >= aim_classifier) << " |\n"
    << "| second-run changes per participant (pre + post, learned trees) | "
    << (learned_means.n ? f2(second) : std::string("n/a"))
    << " | <= " << f2(paper::kAimSecondRunChanges) << " | "
    << f2(paper::kSecondRunPre + paper::kSecondRunPost) << " (" << f2(paper::kSecondRunPre) << " + "
    << f2(paper::kSecondRunPost) << ") | "
    << yes(learned_means.n && second <= paper::kAimSecondRunChanges) << " |\n\n";

  s << "## Figure 7A: the pipeline per participant\n\n"
    << "A tree is *built* from a labelling when Alg. 1 and Alg. 2 return one (G does not hold at "
       "any demonstration's start, and the planner's self-simulation reaches G from every "
       "start) that holds an action node for every action the participant demonstrated: the "
       "paper's criterion (\"meaningful conditions could be extracted and an executable BT was "
       "successfully built\", §4.3). Stricter, *= the true labels' tree*: the tree from the "
       "classifier's labels also has the shape (nodes, condition features, actions) of the tree "
       "from the true labels. *First run*: the tree (classifier's if it is the true labels' "
       "tree, else true labels', else the fallback) executed and refined by the simulated "
       "teacher; *after refinement*: the refined tree run again from a new start.\n\n"
    << "| step | measured | paper |\n|---|---|---|\n"
    << "| segmentation exact (all demonstrations) | " << f.seg << "/" << n << " | "
    << paper::kSegmentationExact << "/20 |\n"
    << "| BT built from classifier labels | " << f.bt_classifier_built << "/" << n << " | "
    << paper::kBtClassifierLabels << "/20 |\n"
    << "| BT from classifier labels = the true labels' tree | " << f.bt_classifier << "/" << n
    << " | |\n"
    << "| BT built from true labels | " << f.bt_true << "/" << n << " | " << paper::kBtTrueLabels
    << "/20 |\n"
    << "| task done in the first run | " << f.first << "/" << n << " | " << paper::kTaskDoneWithUser
    << "/20 |\n"
    << "| task done after refinement (second run) | " << f.second << "/" << n << " | "
    << paper::kTaskDoneWithUser << "/20 |\n\n";

  s << "Per participant (runs: pre/post changes):\n\n"
    << "| participant | demos exact | BT classifier | BT true labels | tree run | first run | "
       "second run | reactivity | extension |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& p : r.rows) {
    int ok = 0;
    for (bool b : p.reactivity) ok += b;
    s << "| " << p.id << " | " << p.demos_exact << "/" << p.demos << " | "
      << (p.bt_classifier         ? std::string("yes, the true labels' tree")
          : p.bt_classifier_built ? "built; " + p.bt_classifier_reason
                                  : "no: " + p.bt_classifier_reason)
      << " | " << (p.bt_true ? std::string("yes") : "no: " + p.bt_true_reason) << " | "
      << p.model_used << " | " << run_cell(p.first) << " | " << run_cell(p.second) << " | "
      << (p.reactivity.empty() ? std::string("-")
                               : std::to_string(ok) + "/" + std::to_string(p.reactivity.size()))
      << " | " << run_cell(p.extension) << " |\n";
  }

  s << "\n## Table 1: classifiers, leave-one-participant-out, base cohort (" << r.participants
    << " participants)\n\n"
    << "Per-frame scores are means over the folds (the paper's argmax); *decoded*: the "
       "segmenter's Viterbi decoder; exact seq.: held-out demonstrations whose action sequence "
       "is exactly right.\n\n"
    << segmentation_table(r, "base", paper::kTable1);
  if (r.extended_participants > 0) {
    // Demonstrations of each cohort, from the study's classifier's folds
    // (every model holds out the same demonstrations).
    int base_demos = 0, extended_demos = 0;
    for (const auto& f : r.folds)
      if (f.model == r.classifier) (f.cohort == "base" ? base_demos : extended_demos) += f.demos;
    const int total = r.participants + r.extended_participants;
    s << "\n## Table 2: extended cohort (" << total << " participants)\n\n"
      << "The base cohort and " << r.extended_participants
      << (r.extended_participants == 1 ? " more participant: " : " more participants: ")
      << extended_demos << " demonstrations (" << extended_demos - base_demos
      << " more than Table 1's " << base_demos << "), leave-one-participant-out over all " << total
      << " (each fold trains on the other " << total - 1 << "). The paper's Table 2 added "
      << paper::kTable2Cohort
      << " to Table 1's data (§4.3.1); here the added demonstrations are drawn as the base "
         "cohort's (the study's profile and start states).\n\n"
      << segmentation_table(r, "extended", paper::kTable2);
  } else
    s << "\nTable 2 (extended cohort): not run (`eval study --extended N` runs it).\n";

  const Table4 t = table4(r);
  s << "\n## Table 4: condition changes, first and second run\n\n"
    << "Over the " << learned_means.n
    << " participants whose own learned tree ran (the paper excludes the fallback tree's, as "
       "here). Counts are asked-for plus followed changes (of which followed, widened without a "
       "question along a confirmed action's motion, in brackets).\n\n"
    << "| per participant | measured first | paper first | measured second | paper second |\n"
    << "|---|---|---|---|---|\n"
    << "| pre-conditions | " << f2(learned_means.first_pre) << " | " << f2(paper::kFirstRunPre)
    << " | " << f2(learned_means.second_pre) << " | " << f2(paper::kSecondRunPre) << " |\n"
    << "| post-conditions | " << f2(learned_means.first_post) << " | " << f2(paper::kFirstRunPost)
    << " | " << f2(learned_means.second_post) << " | " << f2(paper::kSecondRunPost) << " |\n"
    << "| all " << all_means.n << " who ran (fallback included): pre + post | "
    << f2(all_means.first_pre + all_means.first_post) << " | | "
    << f2(all_means.second_pre + all_means.second_post) << " | |\n\n";
  s << "| condition | action | feature | first run | second run |\n|---|---|---|---|---|\n";
  for (int side = 0; side < 2; ++side) {
    const ChangeTable::Cells* c = side == 0 ? t.pre : t.post;
    std::map<std::string, std::set<std::string>> rows;
    for (int k = 0; k < 2; ++k)
      for (const auto& [action, features] : c[k])
        for (const auto& [feature, v] : features) rows[action].insert(feature);
    for (const auto& [action, features] : rows)
      for (const auto& feature : features) {
        auto with_followed = [&](int k) {
          const int followed = side == 0 ? cell(t.followed[k], action, feature) : 0;
          return std::to_string(cell(c[k], action, feature)) +
                 (followed ? " (" + std::to_string(followed) + " followed)" : "");
        };
        s << "| " << (side == 0 ? "pre" : "post") << " | " << action << " | " << feature << " | "
          << with_followed(0) << " | " << with_followed(1) << " |\n";
      }
  }
  s << "\nPer action, beside the paper's totals (first run / second run):\n\n"
    << "| action | pre measured | pre paper | post measured | post paper "
       "|\n|---|---|---|---|---|\n";
  for (const auto& action : table4_actions(t)) {
    const std::string& key = action;
    auto pp = paper::kTable4Pre.find(key);
    auto pq = paper::kTable4Post.find(key);
    auto pair = [](auto it, const auto& map) {
      return it == map.end()
                 ? std::string("-")
                 : std::to_string(it->second.first) + " / " + std::to_string(it->second.second);
    };
    s << "| " << key << " | " << action_total(t.pre[0], action) << " / "
      << action_total(t.pre[1], action) << " | " << pair(pp, paper::kTable4Pre) << " | "
      << action_total(t.post[0], action) << " / " << action_total(t.post[1], action) << " | "
      << pair(pq, paper::kTable4Post) << " |\n";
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
    int trials = 0, ok = 0;
    for (const auto& p : r.rows)
      for (bool b : p.reactivity) {
        ++trials;
        ok += b;
      }
    s << "Scenario `" << r.reactivity_scenario << "`, " << r.reactivity_trials
      << " trial(s) per participant with the refined tree and no teacher: **" << ok << "/" << trials
      << "** done. The paper shows one such run (Figure 10), done.\n";
  }

  s << "\n## Figure 11: the tree extended to an unseen start state\n\n";
  if (r.extension_scenario.empty()) {
    s << "Not run (the study block names no extension scenario).\n";
  } else {
    int ran = 0, ok = 0, grown = 0, changes = 0;
    for (const auto& p : r.rows)
      if (p.extension.ran) {
        ++ran;
        ok += p.extension.success;
        grown += p.extension.grown > 0;
        changes += p.extension.pre + p.extension.post;
      }
    s << "Scenario `" << r.extension_scenario
      << "`: the refined tree run with the teacher, who demonstrates the missing actions: **" << ok
      << "/" << ran << "** done, " << grown << " tree(s) extended, "
      << (ran ? f2(static_cast<double>(changes) / ran) : std::string("n/a"))
      << " condition changes per participant. The paper shows one extension (Figure 11), "
         "done.\n";
  }
  return s.str();
}

std::string figure7a_svg(const StudyResults& r) {
  const Figure7 f = figure7(r);
  const double scale = paper::kMainParticipants > 0 && !r.rows.empty()
                           ? r.rows.size() / static_cast<double>(paper::kMainParticipants)
                           : 1.0;
  return bar_chart("Figure 7A: participants per pipeline step (paper scaled to " +
                       std::to_string(r.rows.size()) + ")",
                   "participants",
                   {"segmentation exact", "BT (classifier labels)", "= true labels' BT",
                    "BT (true labels)", "done, first run", "done, second run"},
                   {{"measured",
                     kMeasured,
                     {double(f.seg), double(f.bt_classifier_built), double(f.bt_classifier),
                      double(f.bt_true), double(f.first), double(f.second)}},
                    {"paper",
                     kPaper,
                     {paper::kSegmentationExact * scale, paper::kBtClassifierLabels * scale, 0.0,
                      paper::kBtTrueLabels * scale, paper::kTaskDoneWithUser * scale,
                      paper::kTaskDoneWithUser * scale}}},
                   static_cast<double>(r.rows.size()));
}

std::string table4_svg(const StudyResults& r) {
  const ChangeMeans m = change_means(r, true);
  return bar_chart(
      "Table 4: condition changes per participant (learned trees)", "changes per participant",
      {"pre, first run", "post, first run", "pre, second run", "post, second run"},
      {{"measured", kMeasured, {m.first_pre, m.first_post, m.second_pre, m.second_post}},
       {"paper",
        kPaper,
        {paper::kFirstRunPre, paper::kFirstRunPost, paper::kSecondRunPre, paper::kSecondRunPost}}});
}

std::string figure10_svg(const StudyResults& r) {
  int trials = 0, ok = 0, ext = 0, ext_ok = 0;
  for (const auto& p : r.rows) {
    for (bool b : p.reactivity) {
      ++trials;
      ok += b;
    }
    if (p.extension.ran) {
      ++ext;
      ext_ok += p.extension.success;
    }
  }
  const double nan = std::nan("");
  return bar_chart(
      "Figure 10 / 11: success rate of the reactivity trials and the extension", "share done",
      {"reactivity (" + r.reactivity_scenario + ")", "extension (" + r.extension_scenario + ")"},
      {{"measured",
        kMeasured,
        {trials ? double(ok) / trials : nan, ext ? double(ext_ok) / ext : nan}},
       {"paper (one shown run)", kPaper, {1.0, 1.0}}},
      1.0);
}

}  // namespace ilbert
