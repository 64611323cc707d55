// ilbert validate | plugins | demos
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "ilbert/demo_source.hpp"
#include "ilbert/files.hpp"
#include "ilbert/pipeline.hpp"
#include "ilbert/session.hpp"

namespace ilbert::cli {

namespace fs = std::filesystem;

void register_commands(CLI::App& app, Options& opts, std::function<int()>& run) {
  register_validate(app, opts, run);
  register_plugins(app, opts, run);
  register_demos(app, opts, run);
  register_learn(app, opts, run);
  register_execute(app, opts, run);
  register_run(app, opts, run);
  register_extract(app, opts, run);
  register_segmentation(app, opts, run);
  register_eval_refinement(app, opts, run);
  register_eval_study(app, opts, run);
  register_eval_results(app, opts, run);
  register_serve_backend(app, opts, run);
  register_record(app, opts, run);
  register_serve(app, opts, run);
}

void register_validate(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "validate", "Check a pipeline file: schema, references, plugins and their params");
  auto file = std::make_shared<std::string>();
  cmd->add_option("PIPELINE", *file, "Pipeline YAML file")->required();
  cmd->callback([&opts, &run, file] {
    run = [&opts, file] {
      auto registry = load_registry(opts);
      Pipeline p = load_pipeline(*file, registry.get());
      // The backend checks the actions' primitives and params; that needs an instance.
      validate_with_plugins(p, *registry);
      nlohmann::json j{{"ok", true},
                       {"pipeline", p.file.string()},
                       {"task", p.task},
                       {"features", p.features.size()},
                       {"actions", p.actions.size()},
                       {"scenarios", p.scenarios.size()}};
      emit(opts, j,
           *file + ": ok (" + std::to_string(p.features.size()) + " features, " +
               std::to_string(p.actions.size()) + " actions, " + std::to_string(p.stages.size()) +
               " stages)");
      return kOk;
    };
  });
}

void register_plugins(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "plugins", "List discovered plugins (ILBERT_PLUGIN_PATH, then the built-in folder)");
  auto schemas = std::make_shared<std::string>();
  cmd->add_option("--dump-schemas", *schemas,
                  "Write each plugin's params schema to DIR/NAME.schema.json");
  auto doc = std::make_shared<std::string>();
  cmd->add_option("--dump-params-doc", *doc,
                  "Write the params tables of every plugin to FILE (docs/plugin-params.md)");
  cmd->callback([&opts, &run, schemas, doc] {
    run = [&opts, schemas, doc] {
      auto registry = load_registry(opts, false);
      nlohmann::json list = nlohmann::json::array();
      std::ostringstream human;
      for (const auto& p : registry->plugins()) {
        list.push_back({{"name", p.name},
                        {"kind", kind_name(p.kind)},
                        {"version", p.version},
                        {"library", p.library.string()}});
        human << p.name << "  " << kind_name(p.kind) << "  " << p.version << "  "
              << p.library.string() << "\n";
      }
      nlohmann::json errors = nlohmann::json::array();
      for (const auto& e : registry->errors()) {
        std::cerr << "error: " << e.str() << "\n";
        errors.push_back({{"library", e.library.string()}, {"reason", e.reason}});
      }
      if (!schemas->empty()) {
        for (const auto& p : registry->plugins())
          write_file_atomic(fs::path(*schemas) / (p.name + ".schema.json"),
                            nlohmann::json::parse(p.params_schema).dump(2) + "\n");
      }
      if (!doc->empty()) write_file_atomic(*doc, params_reference(registry->plugins()));
      emit(opts, {{"ok", errors.empty()}, {"plugins", list}, {"errors", errors}}, human.str());
      return errors.empty() ? kOk : kBadInput;
    };
  });
}

void register_demos(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "demos", "Write demonstration recordings (a seeded cohort) with the pipeline's demo source");
  struct Args {
    std::string pipeline, out, profile;
    int participants = 1;
    std::uint64_t seed = 1;
    bool force = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file")->required();
  cmd->add_option("--out", a->out, "Output folder (new or empty)")->required();
  cmd->add_flag("--force", a->force, "Replace the recordings of an earlier demos in --out");
  cmd->add_option("--participants", a->participants, "Participants in the cohort")
      ->check(positive_count());
  cmd->add_option("--seed", a->seed, "Cohort seed (same seed, same bytes)")->check(seed_range());
  cmd->add_option("--profile", a->profile, "Participant profile of the demo source");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a] {
      confine_writes({a->out});
      auto registry = load_registry(opts);
      Pipeline p = load_pipeline(a->pipeline, registry.get());
      TerminalProgress progress(opts);
      Session session(p, *registry, progress);
      prepare_out_dir(a->out, OutKind::Recordings, a->force, "demos");
      DemoRequest req;
      req.out_dir = a->out;
      req.participants = a->participants;
      req.demos_per_participant = p.demos_per_participant;
      req.seed = a->seed;
      req.profile = a->profile;
      auto dirs = session.make_demos(req);
      nlohmann::json list = nlohmann::json::array();
      for (const auto& d : dirs) list.push_back(d.string());
      emit(opts, {{"ok", true}, {"recordings", list}, {"out", a->out}},
           "wrote " + std::to_string(dirs.size()) + " recordings to " + a->out);
      return kOk;
    };
  });
}

}  // namespace ilbert::cli
