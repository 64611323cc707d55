// The refinement dialogue at a terminal (paper Figure 8B): questions and the
// action list with an info line per action go to stderr (stdout stays for the
// --json summary), answers are read from stdin line by line, so a session can
// be scripted.
#include <iostream>
#include <sstream>

#include "ilbert/demo_source.hpp"
#include "ilbert/params.hpp"
#include "ilbert/recording.hpp"
#include "ilbert/teacher.hpp"

namespace {

using namespace ilbert;

struct Settings {
  bool show_values = true;
  std::string profile = "careful";
  int demonstrations = 3;
  std::uint64_t seed = 1;
};

const Params<Settings>& settings_params() {
  // clang-format off
  static const auto p = Params<Settings>("terminal_teacher params")
      .add("show_values", &Settings::show_values, "Print the current feature values with each question.")
      .add("profile", &Settings::profile, "Demo-source profile used by 'synthesize'.")
      .add("demonstrations", &Settings::demonstrations, "Demonstrations 'synthesize' makes.").min(1)
      .add("seed", &Settings::seed, "Seed of the demonstrations 'synthesize' makes (the k-th request uses seed * 1000 + k).").min(0);
  // clang-format on
  return p;
}

std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  return s.substr(i);
}

class TerminalTeacher : public Teacher {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    s_ = settings_params().read(params, context.where);
    if (context.pipeline) entities_ = context.pipeline->entity_names();
  }

  Answer ask(const Question& q, const TeacherContext& ctx) override {
    std::ostream& out = std::cerr;
    out << "\n" << q.text << "\n";
    if (s_.show_values)
      for (size_t i = 0; i < q.feature_names.size() && i < q.feature_values.size(); ++i)
        out << "    " << q.feature_names[i] << " = " << q.feature_values[i] << "\n";
    Answer a;
    switch (q.kind) {
      case Question::Kind::ConfirmNextAction:
      case Question::Kind::ActionSucceeded:
      case Question::Kind::Contradiction:
        a.yes = yes_no();
        break;
      case Question::Kind::ChooseAction:
        a.action = choose(q);
        break;
      case Question::Kind::Demonstrate:
        a.demos = demonstrate(q, ctx);
        break;
    }
    return a;
  }

 private:
  std::string line() {
    std::cerr << "> " << std::flush;
    std::string s;
    if (!std::getline(std::cin, s))
      throw InputError(SourceLocation{"<stdin>"},
                       "terminal_teacher: no more answers (stdin closed)");
    return trim(s);
  }

  bool yes_no() {
    for (;;) {
      std::cerr << "[y/n] ";
      const std::string s = line();
      if (s == "y" || s == "yes") return true;
      if (s == "n" || s == "no") return false;
      std::cerr << "please answer y or n\n";
    }
  }

  void list(const Question& q) {
    for (size_t i = 0; i < q.options.size(); ++i) {
      std::cerr << "  " << (i + 1) << ") " << q.options[i]
                << (q.options[i] == q.suggestion ? "  (suggested)" : "");
      if (i < q.infos.size() && !q.infos[i].empty()) std::cerr << "  - " << q.infos[i];
      std::cerr << "\n";
    }
    std::cerr << "  0) none of these: I will demonstrate what is missing\n"
              << "  done) the task is already finished\n";
  }

  std::string choose(const Question& q) {
    list(q);
    for (;;) {
      std::cerr << "number or name" << (q.suggestion.empty() ? "" : ", empty for the suggestion")
                << ", ? for the list\n";
      const std::string s = line();
      if (s.empty() && !q.suggestion.empty()) return q.suggestion;
      if (s == "?") {
        list(q);
        continue;
      }
      if (s == "0" || s == "none") return "";
      if (s == kTaskDone) return kTaskDone;
      for (size_t i = 0; i < q.options.size(); ++i)
        if (s == q.options[i] || s == std::to_string(i + 1)) return q.options[i];
      std::cerr << "'" << s << "' is not one of the actions\n";
    }
  }

  std::vector<std::filesystem::path> demonstrate(const Question& q, const TeacherContext& ctx) {
    std::cerr << "Record the demonstrations and give their folder, or type\n"
              << "  synthesize ACTION...   to have the pipeline's demo source show these actions "
                 "from here\n"
              << "  synthesize ACTION... keep ENTITY...   the first from here, the others from a "
                 "scene set up anew but for these entities\n";
    for (size_t i = 0; i < q.options.size(); ++i) std::cerr << "    " << q.options[i] << "\n";
    for (;;) {
      const std::string s = line();
      if (s == "none") return {};
      if (s.rfind("synthesize", 0) == 0) {
        std::istringstream words(s.substr(10));
        DemoRequest req;
        std::set<std::string> keep;
        bool vary = false;
        for (std::string w; words >> w;) {
          if (w == "keep")
            vary = true;
          else if (vary)
            keep.insert(w);
          else
            req.actions.push_back(w);
        }
        if (req.actions.empty()) {
          std::cerr << "name the actions to show, in order\n";
          continue;
        }
        if (!ctx.demos)
          throw InputError("terminal_teacher: the pipeline has no demo source to synthesize with");
        do req.out_dir = ctx.scratch_dir / ("terminal_" + std::to_string(++asked_));
        while (std::filesystem::exists(req.out_dir));  // keep earlier runs' recordings
        req.demos_per_participant = s_.demonstrations;
        req.seed = s_.seed * 1000 + static_cast<std::uint64_t>(asked_);
        req.profile = s_.profile;
        PoseFrame now = ctx.view.poses;
        if (now.entities.empty() && !now.poses.empty()) now.entities = entities_;
        NoProgress quiet;
        return demonstrate_from(*ctx.demos, req, now, vary, keep, quiet);
      }
      try {
        return find_recordings(s);
      } catch (const InputError& e) {
        std::cerr << e.what() << "\n";
      }
    }
  }

  Settings s_;
  int asked_ = 0;
  std::vector<std::string> entities_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(TerminalTeacher, "terminal_teacher", "1.0.0", settings_params())
