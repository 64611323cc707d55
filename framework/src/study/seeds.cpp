// `eval study --seeds A..B`: every figure of the study as the mean and the
// range over the seeds, the aims judged on the means (docs/study.md).
#include <algorithm>
#include <cstdio>
#include <functional>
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

/// One figure per seed: its value, the denominator it is "of" (0: a mean).
struct Figure {
  std::string name;
  std::function<double(const StudyResults&)> value;
  std::function<int(const StudyResults&)> of;  // null: a per-participant mean
};

std::vector<Figure> figures() {
  auto n = [](const StudyResults& r) { return static_cast<int>(r.rows.size()); };
  auto f7 = [](int Figure7::*field) {
    return [field](const StudyResults& r) { return double(figure7(r).*field); };
  };
  return {
      {"segmentation exact, per frame (paper's)", f7(&Figure7::seg_argmax), n},
      {"segmentation exact, decoded", f7(&Figure7::seg_decoded), n},
      {"BT built from classifier labels", f7(&Figure7::bt_classifier_built), n},
      {"BT built from classifier labels, lenient", f7(&Figure7::bt_classifier_lenient), n},
      {"BT from classifier labels = true labels' tree", f7(&Figure7::bt_classifier_same), n},
      {"BT built from true labels", f7(&Figure7::bt_true), n},
      {"task done in the first run, own tree", f7(&Figure7::first_own), n},
      {"task done in the first run, every tree", f7(&Figure7::first), n},
      {"task done after refinement, every tree", f7(&Figure7::second), n},
      {"first-run changes per participant, every kind (own trees)",
       [](const StudyResults& r) { return change_means(r, true).total(0); }, nullptr},
      {"second-run changes per participant, every kind (own trees)",
       [](const StudyResults& r) { return change_means(r, true).total(1); }, nullptr},
      {"second-run propagated changes per participant (own trees)",
       [](const StudyResults& r) { return change_means(r, true).propagated[1]; }, nullptr},
      {"second-run retries per participant (own trees)",
       [](const StudyResults& r) { return change_means(r, true).retries[1]; }, nullptr},
      {"reactivity trials that reached the disturbance",
       [](const StudyResults& r) { return double(reactivity(r).ran); },
       [](const StudyResults& r) { return reactivity(r).trials; }},
      {"reactivity trials done (of those that reached it)",
       [](const StudyResults& r) { return double(reactivity(r).done); },
       [](const StudyResults& r) { return reactivity(r).ran; }},
      {"extension done", [](const StudyResults& r) { return double(extension(r).done); },
       [](const StudyResults& r) { return extension(r).ran; }},
  };
}

std::string cell(const Figure& f, const StudyResults& r) {
  const double v = f.value(r);
  return f.of ? fmt("%.0f", v) + "/" + std::to_string(f.of(r)) : fmt("%.2f", v);
}

}  // namespace

std::string study_seeds_markdown(const std::vector<StudyResults>& runs) {
  std::ostringstream s;
  if (runs.empty()) return s.str();
  const StudyResults& first = runs.front();
  s << "## Over " << runs.size() << " seeds (" << first.seed << " to " << runs.back().seed
    << ")\n\n"
    << "Each seed a whole study of " << first.participants
    << " participants (its own cohort, users and start states): every figure per seed, then the "
       "mean and the range over the seeds. Each seed's report is `seed_S/results.md`.\n\n"
    << "| figure |";
  for (const auto& r : runs) s << " seed " << r.seed << " |";
  s << " mean | range |\n|---|";
  for (std::size_t k = 0; k < runs.size() + 2; ++k) s << "---|";
  s << "\n";
  for (const Figure& f : figures()) {
    s << "| " << f.name << " |";
    double sum = 0, lo = 1e300, hi = -1e300;
    for (const auto& r : runs) {
      const double v = f.value(r);
      sum += v;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      s << " " << cell(f, r) << " |";
    }
    const double mean = sum / static_cast<double>(runs.size());
    const char* format = f.of ? "%.1f" : "%.2f";
    s << " " << fmt(format, mean) << " | " << fmt(format, lo) << " - " << fmt(format, hi) << " |\n";
  }

  // The aims on the means over the seeds.
  auto mean_of = [&](const std::string& name, bool share) {
    for (const Figure& f : figures())
      if (f.name == name) {
        double sum = 0;
        for (const auto& r : runs) {
          const double of = f.of ? f.of(r) : 1;
          sum += share ? (of > 0 ? f.value(r) / of : 0) : f.value(r);
        }
        return sum / static_cast<double>(runs.size());
      }
    return 0.0;
  };
  const double of20 = study_aims::kParticipants;
  struct Aim {
    std::string figure;
    int aim;  // of 20; < 0: a per-participant mean at most kAimSecondRunChanges
  };
  const std::vector<Aim> aims = {
      {"BT built from true labels", study_aims::kBtTrue},
      {"BT built from classifier labels", study_aims::kBtClassifier},
      {"task done in the first run, own tree", study_aims::kFirstRunOwnTree},
      {"second-run changes per participant, every kind (own trees)", -1},
      {"reactivity trials done (of those that reached it)", study_aims::kReactivity},
      {"extension done", study_aims::kExtension}};
  s << "\nThe aims on the means over the seeds (shares scaled to 20):\n\n"
    << "| aim | mean | aim | met |\n|---|---|---|---|\n";
  for (const Aim& a : aims) {
    if (a.aim < 0) {
      const double m = mean_of(a.figure, false);
      s << "| " << a.figure << " | " << fmt("%.2f", m)
        << " | <= " << fmt("%.2f", study_aims::kSecondRunChanges) << " | "
        << (m <= study_aims::kSecondRunChanges ? "yes" : "no") << " |\n";
    } else {
      const double m = mean_of(a.figure, true) * of20;
      s << "| " << a.figure << " | " << fmt("%.1f", m) << "/20 | >= " << a.aim << "/20 | "
        << (m >= a.aim ? "yes" : "no") << " |\n";
    }
  }
  return s.str();
}

}  // namespace ilbert
