// ilbert record: demonstrations from the pipeline's capture source (e.g.
// camera_rgbd): start at once, one take per --takes, each ending when the
// source ends, after the source's max_frames, or on Ctrl-C.
#include "commands.hpp"
#include "ilbert/session.hpp"

namespace ilbert::cli {

void register_record(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "record", "Record demonstrations from the pipeline's demo source (camera_rgbd: a camera)");
  struct Args {
    std::string pipeline, out;
    int takes = 1;
    bool force = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file")->required();
  cmd->add_option("--out", a->out, "Output folder (new or empty)")->required();
  cmd->add_option("--takes", a->takes, "Demonstrations to record, one after the other")
      ->check(positive_count());
  cmd->add_flag("--force", a->force, "Replace the recordings of an earlier record in --out");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a] {
      auto registry = load_registry(opts);
      Pipeline p = load_pipeline(a->pipeline, registry.get());
      TerminalProgress progress(opts);
      Session session(p, *registry, progress);
      prepare_out_dir(a->out, OutKind::Recordings, a->force, "record");
      DemoRequest req;
      req.out_dir = a->out;
      req.demos_per_participant = a->takes;
      const auto dirs = session.make_demos(req);
      nlohmann::json list = nlohmann::json::array();
      for (const auto& d : dirs) list.push_back(d.string());
      emit(opts, {{"ok", true}, {"recordings", list}, {"out", a->out}},
           "recorded " + std::to_string(dirs.size()) + " demonstrations into " + a->out);
      return kOk;
    };
  });
}

}  // namespace ilbert::cli
