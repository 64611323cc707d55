// The plugin conformance kit. Usage:
//   ilbert_conformance --plugin LIB.so --pipeline PIPELINE.yaml [catch2 options]
// Loads LIB.so, configures its plugin from the pipeline's stage that uses it
// (or with default params), and runs the contract tests of the plugin's kind.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <iostream>

#include "kit.hpp"

namespace ilbert::conformance {
KitConfig& config() {
  static KitConfig c;
  return c;
}
}  // namespace ilbert::conformance

int main(int argc, char** argv) {
  using ilbert::conformance::config;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if ((a == "--plugin" || a == "--pipeline") && i + 1 < argc) {
      (a == "--plugin" ? config().plugin : config().pipeline) = argv[++i];
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (config().plugin.empty() || config().pipeline.empty()) {
    std::cerr
        << "usage: ilbert_conformance --plugin LIB.so --pipeline PIPELINE.yaml [catch2 options]\n";
    return 2;
  }
  ilbert::conformance::load_kit();
  if (!config().error.empty()) {
    std::cerr << config().error << "\n";
    return 2;
  }
  Catch::Session session;
  // Only the contract of the plugin's kind runs.
  std::string tag = std::string("[") + ilbert::kind_name(config().kind) + "]";
  std::vector<char*> args(rest.begin(), rest.end());
  bool has_filter = false;
  for (size_t i = 1; i < args.size(); ++i)
    if (args[i][0] != '-') has_filter = true;
  if (!has_filter) args.push_back(tag.data());
  return session.run(static_cast<int>(args.size()), args.data());
}
