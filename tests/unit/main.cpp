// The unit suite's entry point: Catch2's, with the kernel's info log (every
// action started, every dialogue line) silenced unless ILBERT_TEST_LOG is set.
#define CATCH_CONFIG_RUNNER
#include <spdlog/spdlog.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <string>

int main(int argc, char* argv[]) {
  if (!std::getenv("ILBERT_TEST_LOG")) spdlog::set_level(spdlog::level::warn);
  // Under `make sanitize` the suite's own process keeps LeakSanitizer (it
  // read ASAN_OPTIONS at its start); the `ilbert` processes the tests start
  // run without its exit-time scan, whose tracer thread now and then dies
  // of a signal in a child and turns a passing run into exit 86 without any
  // leak ("Tracer caught signal 11", docs/reliability.md). ASan and UBSan
  // stay on in them.
  if (const char* asan = std::getenv("ASAN_OPTIONS")) {
    const std::string children = std::string(asan) + ":detect_leaks=0";
    setenv("ASAN_OPTIONS", children.c_str(), 1);
  }
  return Catch::Session().run(argc, argv);
}
