// The refinement dialogue in a browser (paper Figure 8B): the question goes
// to the process's DialogueChannel, where `ilbert serve` shows it to every
// open page and hands back the first answer. Extra demonstrations are asked
// for on the page's Demonstrate controls; with a synthetic demo source the
// teacher records them here, the first from the state the robot is stuck in
// and the others from a scene set up anew but for the entities the person
// chose to keep.
#include <algorithm>
#include <set>

#include "ilbert/demo_source.hpp"
#include "ilbert/dialogue.hpp"
#include "ilbert/params.hpp"
#include "ilbert/teacher.hpp"

namespace {

using namespace ilbert;

struct Settings {
  std::string profile = "careful";
  int demonstrations = 3;
  std::uint64_t seed = 1;
};

const Params<Settings>& settings_params() {
  // clang-format off
  static const auto p = Params<Settings>("web_teacher params", "The refinement dialogue in the browser pages of `ilbert serve` (docs/web.md).")
      .add("profile", &Settings::profile, "Demo-source profile of extra demonstrations when the page names none.")
      .add("demonstrations", &Settings::demonstrations, "Extra demonstrations recorded per request.").min(1)
      .add("seed", &Settings::seed, "Seed of the extra demonstrations (the k-th request uses seed * 1000 + k).").min(0);
  // clang-format on
  return p;
}

class WebTeacher : public Teacher {
 public:
  void configure(const YAML::Node& params, const PluginContext& context) override {
    s_ = settings_params().read(params, context.where);
    if (context.pipeline) {
      entities_ = context.pipeline->entity_names();
      for (const auto& a : context.pipeline->actions) actions_.push_back(a.name);
    }
  }

  Answer ask(const Question& q, const TeacherContext& ctx) override {
    DialogueReply r = DialogueChannel::process().ask(q);
    Answer a;
    switch (q.kind) {
      case Question::Kind::ConfirmNextAction:
      case Question::Kind::ActionSucceeded:
      case Question::Kind::Contradiction:
        a.yes = r.yes;
        break;
      case Question::Kind::ChooseAction:
        a.action = r.action;
        break;
      case Question::Kind::Demonstrate:
        a.demos = demonstrate(r, ctx);
        break;
    }
    return a;
  }

 private:
  std::vector<std::filesystem::path> demonstrate(const DialogueReply& r,
                                                 const TeacherContext& ctx) {
    if (r.show.empty()) return {};
    for (const auto& name : r.show)
      if (std::find(actions_.begin(), actions_.end(), name) == actions_.end())
        throw InputError("web_teacher: '" + name + "' is not an action of the pipeline");
    if (!ctx.demos)
      throw InputError("web_teacher: the pipeline has no demo source to demonstrate with");
    DemoRequest req;
    do req.out_dir = ctx.scratch_dir / ("web_" + std::to_string(++asked_));
    while (std::filesystem::exists(req.out_dir));  // earlier runs' recordings stay
    req.demos_per_participant = s_.demonstrations;
    req.seed = s_.seed * 1000 + static_cast<std::uint64_t>(asked_);
    req.profile = r.profile.empty() ? s_.profile : r.profile;
    req.actions = r.show;
    PoseFrame now = ctx.view.poses;
    if (now.entities.empty() && !now.poses.empty()) now.entities = entities_;
    const std::set<std::string> keep(r.keep.begin(), r.keep.end());
    NoProgress quiet;
    return demonstrate_from(*ctx.demos, req, now, true, keep, quiet);
  }

  Settings s_;
  int asked_ = 0;
  std::vector<std::string> entities_;
  std::vector<std::string> actions_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(WebTeacher, "web_teacher", "1.0.0", settings_params())
