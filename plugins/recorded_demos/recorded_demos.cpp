// Demo source for recordings already on disk (a study's folder): yields every
// recording under `dir`, optionally only some participants.
#include <filesystem>
#include <set>

#include "ilbert/demo_source.hpp"
#include "ilbert/params.hpp"
#include "ilbert/recording.hpp"

namespace {

namespace fs = std::filesystem;

struct Settings {
  std::string dir = "recordings";
  std::vector<std::string> participants;
};

const ilbert::Params<Settings>& settings_params() {
  // clang-format off
  static const auto p = ilbert::Params<Settings>("recorded_demos params")
      .add("dir", &Settings::dir, "Folder of recordings (or one recording), relative to the pipeline file.").format("path")
      .add("participants", &Settings::participants, "Only these participants; empty = all.");
  // clang-format on
  return p;
}

class RecordedDemos : public ilbert::DemoSource {
 public:
  void configure(const YAML::Node& params, const ilbert::PluginContext& context) override {
    const Settings s = settings_params().read(params, context.where);
    dir_ = fs::path(s.dir).is_absolute() ? fs::path(s.dir) : context.base_dir / s.dir;
    participants_.insert(s.participants.begin(), s.participants.end());
    where_ = context.where;
  }

  std::vector<fs::path> produce(const ilbert::DemoRequest& request,
                                ilbert::Progress& progress) override {
    (void)request;  // recorded demonstrations are what they are: no seed, no profile
    std::vector<fs::path> out;
    for (const auto& dir : ilbert::find_recordings(dir_)) {
      if (!participants_.empty()) {
        auto rec = ilbert::Recording::load(dir);
        if (!participants_.count(rec.meta.participant)) continue;
      }
      out.push_back(dir);
    }
    if (out.empty())
      throw ilbert::InputError(where_,
                               "no recording of the selected participants under " + dir_.string());
    progress.update("recordings", static_cast<long>(out.size()), static_cast<long>(out.size()));
    return out;
  }

 private:
  fs::path dir_;
  std::set<std::string> participants_;
  ilbert::SourceLocation where_;
};

}  // namespace

ILBERT_REGISTER_PLUGIN_PARAMS(RecordedDemos, "recorded_demos", "1.0.0", settings_params())
