// ilbert serve-backend: the pipeline's own backend (e.g. the tabletop
// simulator) as the robot-side process of the robot protocol, so a pipeline
// whose stages.backend is net_backend runs against it from another process.
// The server is the framework's robot library's (ilbert/robot_server.hpp);
// this file parses the arguments and makes the backend per client hello.
#include <atomic>
#include <csignal>
#include <iostream>

#include "commands.hpp"
#include "ilbert/robot_server.hpp"
#include "ilbert/session.hpp"

namespace ilbert::cli {

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop = true; }
}  // namespace

void register_serve_backend(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "serve-backend",
      "Serve the pipeline's backend to net_backend clients (docs/robot-protocol.md)");
  struct Args {
    std::string pipeline, bind;
    int watchdog_ms = 1000;
    int owner_timeout_ms = 60000;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file (its stages.backend is served)")
      ->required();
  cmd->add_option("--bind", a->bind, "ZeroMQ endpoint, e.g. tcp://127.0.0.1:5555 or ipc:///tmp/r")
      ->required();
  cmd->add_option("--watchdog-ms", a->watchdog_ms,
                  "Halt a running action when the client is silent this long");
  cmd->add_option("--owner-timeout-ms", a->owner_timeout_ms,
                  "Another client may take the session once its owner is silent this long");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a]() -> int {
      // Before anything loads: ZeroMQ would bind tcp://127.0.0.1:99999 as
      // port 34463.
      if (const std::string problem = net::address_problem(a->bind, true); !problem.empty())
        throw InputError(SourceLocation{"--bind"}, problem);
      if (a->owner_timeout_ms < 1)
        throw InputError(SourceLocation{"--owner-timeout-ms"}, "must be at least 1");
      auto registry = load_registry(opts);
      const Pipeline pipeline = load_pipeline(a->pipeline, registry.get());
      const StageSpec* stage = pipeline.stage("backend");
      if (!stage)
        throw InputError(SourceLocation{pipeline.file.string()},
                         "serve-backend: the pipeline declares no stages.backend to serve");
      if (stage->plugin == "net_backend")
        throw InputError(stage->where,
                         "serve-backend: stages.backend is net_backend itself; serve a pipeline "
                         "whose backend is the robot or simulator");
      if (a->watchdog_ms < 1)
        throw InputError(SourceLocation{"--watchdog-ms"}, "must be at least 1");
      // Per hello: the stage's params with the client's `robot` params merged
      // in (errors at the client's place), bound to the client's actions.
      auto factory = [&](const YAML::Node& robot, const std::vector<ActionSpec>& actions,
                         const SourceLocation& where) -> std::shared_ptr<Backend> {
        PluginContext ctx = stage_context(pipeline, "backend", stage);
        if (!where.file.empty() && robot.IsMap() && robot.size() > 0) ctx.where = where;
        std::shared_ptr<Backend> backend =
            registry->create<Backend>(stage->plugin, merge_yaml(stage->params, robot), ctx);
        backend->bind_actions(actions);
        return backend;
      };
      net::RobotServerOptions o;
      o.bind = a->bind;
      o.watchdog_ms = a->watchdog_ms;
      o.owner_timeout_ms = a->owner_timeout_ms;
      o.name = "ilbert serve-backend " + stage->plugin;
      net::RobotServer server(factory, o);
      const std::string endpoint = server.bind();
      std::signal(SIGINT, on_stop_signal);
      std::signal(SIGTERM, on_stop_signal);
      // The first stdout line says where it listens (tests wait for it).
      if (opts.json)
        std::cout << nlohmann::json({{"listening", endpoint}}).dump() << std::endl;
      else
        std::cout << "listening on " << endpoint << std::endl;
      server.serve(g_stop);
      return kOk;
    };
  });
}

}  // namespace ilbert::cli
