// `eval tasks`: the per-task summary of docs/results.md, one row per study.
// Nothing here names a task: the rows are the studies given, in their order.
#include <cstdio>
#include <sstream>

#include "report_data.hpp"

namespace ilbert {

using namespace study_report;

std::string study_tasks_markdown(const std::vector<StudyResults>& runs) {
  std::ostringstream s;
  s << "## Every task: one study each\n\n"
    << "One `eval study` per task (`eval tasks`), on the paper's protocol: the participant's own "
       "classifier tree runs (the fallback tree without one), *built* needs every action of the "
       "task's action set, every change counted. First and second run done count every tree, "
       "the own trees beside; the changes are per participant whose own tree ran. *not run*: "
       "the task's study block names no such scenario.\n\n"
    << "| task | participants | seed | classifier | BT built from classifier labels | BT built "
       "from true labels | first run done, every tree | second run done, every tree | second-run "
       "changes per "
       "participant (own trees) | reactivity | extension |\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto of = [](int k, int n) { return std::to_string(k) + "/" + std::to_string(n); };
  for (const auto& r : runs) {
    const int n = static_cast<int>(r.rows.size());
    const Figure7 f = figure7(r);
    const ChangeMeans own = change_means(r, true);
    const Trials re = reactivity(r), ext = extension(r);
    char changes[32];
    std::snprintf(changes, sizeof changes, "%.2f", own.total(1));
    s << "| " << r.task << " | " << n << " | " << r.seed << " | " << r.classifier << " | "
      << of(f.bt_classifier_built, n) << " | " << of(f.bt_true, n) << " | " << of(f.first, n)
      << " (own trees " << of(f.first_own, f.own) << ") | " << of(f.second, n) << " (own trees "
      << of(f.second_own, f.own) << ") | " << (own.n ? std::string(changes) : std::string("n/a"))
      << " | " << (re.ran ? of(re.done, re.ran) : std::string("not run")) << " | "
      << (ext.ran ? of(ext.done, ext.ran) : std::string("not run")) << " |\n";
  }
  return s.str();
}

}  // namespace ilbert
