// The SVG plots of `eval study` (written by the kernel, no plotting
// dependency): Figure 7A, Table 4, Figures 10 and 11, each beside the paper's.
#include <algorithm>
#include <cmath>
#include <cstdio>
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

}  // namespace

std::string figure7a_svg(const StudyResults& r) {
  const Figure7 f = figure7(r);
  const StudyReference& ref = r.reference;
  const double nan = std::nan("");
  std::vector<Series> series = {
      {"measured",
       kMeasured,
       {double(f.seg_argmax), double(f.seg_decoded), double(f.bt_classifier_built),
        double(f.bt_true), double(f.first_own), double(f.first), double(f.second)}}};
  // The paper's bars only where the study block has its figures.
  if (!ref.empty()) {
    const double scale = r.rows.empty() ? 1.0 : r.rows.size() / double(ref.participants);
    auto bar = [&](const char* step) {
      auto it = ref.figure7a.find(step);
      return it == ref.figure7a.end() ? nan : it->second * scale;
    };
    series.push_back(
        {"paper",
         kPaper,
         {bar("segmentation_exact"), nan, bar("bt_classifier_labels"), bar("bt_true_labels"),
          bar("first_run_own_tree"), bar("task_done"), bar("task_done")}});
  }
  return bar_chart("Figure 7A: participants per pipeline step" +
                       (ref.empty() ? std::string()
                                    : " (paper scaled to " + std::to_string(r.rows.size()) + ")"),
                   "participants",
                   {"segmentation exact (per frame)", "segmentation exact (decoded)",
                    "BT (classifier labels)", "BT (true labels)", "done, first run (own tree)",
                    "done, first run (all)", "done, second run (all)"},
                   series, static_cast<double>(r.rows.size()));
}

std::string table4_svg(const StudyResults& r) {
  const ChangeMeans m = change_means(r, true);
  const double nan = std::nan("");
  std::vector<Series> series = {
      {"measured",
       kMeasured,
       {m.pre[0], m.post[0], m.retries[0], m.pre[1], m.post[1], m.retries[1]}}};
  if (!r.reference.changes.empty()) {
    auto bar = [&](const char* key) { return paper_change(r.reference, key).value_or(nan); };
    series.push_back(
        {"paper",
         kPaper,
         {bar("first_pre"), bar("first_post"), nan, bar("second_pre"), bar("second_post"), nan}});
  }
  return bar_chart("Table 4: changes per participant, every kind (own trees)",
                   "changes per participant",
                   {"pre, first run", "post, first run", "retries, first run", "pre, second run",
                    "post, second run", "retries, second run"},
                   series);
}

std::string figure10_svg(const StudyResults& r) {
  const Trials re = reactivity(r), ext = extension(r);
  const double nan = std::nan("");
  const StudyReference& ref = r.reference;
  std::vector<Series> series = {
      {"measured",
       kMeasured,
       {re.ran ? double(re.done) / re.ran : nan, ext.ran ? double(ext.done) / ext.ran : nan}}};
  // The paper shows each as one run, done (its block's words): a bar of 1.
  if (!ref.reactivity.empty() || !ref.extension.empty())
    series.push_back({"paper (one shown run)",
                      kPaper,
                      {ref.reactivity.empty() ? nan : 1.0, ref.extension.empty() ? nan : 1.0}});
  return bar_chart(
      "Figure 10 / 11: success rate of the reactivity trials and the extension", "share done",
      {"reactivity (" +
           (r.reactivity_scenario.empty() ? std::string("not run") : r.reactivity_scenario) + ")",
       "extension (" +
           (r.extension_scenario.empty() ? std::string("not run") : r.extension_scenario) + ")"},
      series, 1.0);
}

}  // namespace ilbert
