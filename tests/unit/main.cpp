// The unit suite's entry point: Catch2's, with the kernel's info log (every
// action started, every dialogue line) silenced unless ILBERT_TEST_LOG is set.
#define CATCH_CONFIG_RUNNER
#include <spdlog/spdlog.h>

#include <catch2/catch.hpp>
#include <cstdlib>

int main(int argc, char* argv[]) {
  if (!std::getenv("ILBERT_TEST_LOG")) spdlog::set_level(spdlog::level::warn);
  return Catch::Session().run(argc, argv);
}
