cmake_minimum_required(VERSION 3.22)
project(ilbert VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(ILBERT_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/lib/ilbert/plugins)
set(ILBERT_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/ilbert/plugins)
# One RPATH for the build tree and the install, all $ORIGIN-relative: the
# executables find the kernel in ../lib (the build tree) or ../LIBDIR, the
# plugins two folders up (IlbertPlugin.cmake), the kernel needs none. CMake's
# install-time RPATH editing would pad the build tree's with empty entries,
# which the loader reads as the current directory (tests/unit/test_runpath.cpp).
set(CMAKE_INSTALL_RPATH "$ORIGIN/../lib")
if(NOT CMAKE_INSTALL_LIBDIR STREQUAL "lib")
  list(APPEND CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()
set(CMAKE_BUILD_WITH_INSTALL_RPATH ON)
# Libraries linked from outside the system folders (BehaviorTree.CPP's local
# prefix) are found by their absolute folder, in the build tree and installed.
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

option(ILBERT_BUILD_TESTS "Build the test suite" ON)
option(ILBERT_BUILD_BENCH "Build the benchmarks" ON)
option(ILBERT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (make sanitize)" OFF)
option(ILBERT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; make fuzz)" OFF)
if(ILBERT_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
  set(ILBERT_SANITIZE ON)
endif()
if(ILBERT_SANITIZE)
  # Any finding aborts: a UB report is a failure, not a line in a log.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fcl REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(valijson REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs ml aruco tracking calib3d video)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(IlbertPlugin)

if(ILBERT_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
endif()

add_subdirectory(framework)
# Optional: the BehaviorTree.CPP adapter (sets ILBERT_HAVE_BTCPP).
add_subdirectory(framework/btcpp)
if(ILBERT_BUILD_TESTS)
  # The conformance kit comes before the plugins, which register against it.
  add_subdirectory(tests/conformance)
endif()
add_subdirectory(plugins)
# What `ilbert` needs to run every shipped pipeline, and nothing of the
# tests: the CLI and every in-tree plugin (`make demo` builds only this).
get_property(ilbert_plugin_targets GLOBAL PROPERTY ILBERT_PLUGIN_TARGETS)
add_custom_target(ilbert_runtime)
add_dependencies(ilbert_runtime ilbert_cli ${ilbert_plugin_targets})
if(ILBERT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(ILBERT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(ILBERT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Package config so out-of-tree plugins can find_package(ilbert).
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/ilbertConfig.cmake.in
  ${PROJECT_BINARY_DIR}/ilbertConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ilbert
  PATH_VARS ILBERT_PLUGIN_INSTALL_DIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ilbertConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ilbertConfig.cmake ${PROJECT_BINARY_DIR}/ilbertConfigVersion.cmake
  cmake/IlbertPlugin.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ilbert)
install(EXPORT ilbertTargets NAMESPACE ilbert:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ilbert)
install(DIRECTORY schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ilbert/schemas)
