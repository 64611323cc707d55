# Unit and integration tests (Catch2 v2). Every tests/unit/*.cpp and
# tests/support/*.cpp is part of one executable; the algorithm libraries of
# in-tree plugins are linked so their internals can be tested directly.
file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_executable(ilbert_unit_tests ${unit_sources})
target_include_directories(ilbert_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/plugins)
target_link_libraries(ilbert_unit_tests PRIVATE ilbert_kernel ilbert_web Catch2::Catch2 nlohmann_json::nlohmann_json spdlog::spdlog)
foreach(core ilbert_conditions_core backchaining_core tabletop_common segmentation_core aruco_rgbd_core refinement_core net_backend_core dmp_core)
  if(TARGET ${core})
    target_link_libraries(ilbert_unit_tests PRIVATE ${core})
  endif()
endforeach()
# test_camera_rgbd writes the video file it records from.
find_package(OpenCV 4 REQUIRED COMPONENTS videoio)
target_link_libraries(ilbert_unit_tests PRIVATE opencv_videoio)
target_compile_definitions(ilbert_unit_tests PRIVATE
  ILBERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ILBERT_BINARY_DIR="${PROJECT_BINARY_DIR}"
  ILBERT_CLI="$<TARGET_FILE:ilbert_cli>"
  ILBERT_PLUGIN_DIR="${ILBERT_PLUGIN_OUTPUT_DIR}")
add_dependencies(ilbert_unit_tests ilbert_cli)
# Two entries of about a minute each, so ctest -j2 runs the unit suite on
# both cores: `unit_end_to_end` the files whose cases drive the CLI through
# whole runs, studies and servers (Catch2's -# tags every case with its file),
# `unit` every other file (a new one lands there). One process each, cases in
# a fixed random order.
set(ilbert_end_to_end_files test_camera_rgbd test_web_capture test_study test_study_tasks test_refinement
  test_web_server test_all_pipelines test_net_backend)
set(ilbert_end_to_end_in "")
set(ilbert_end_to_end_out "~[.]")  # exclusions alone would match the hidden cases
foreach(f ${ilbert_end_to_end_files})
  if(ilbert_end_to_end_in)
    string(APPEND ilbert_end_to_end_in ",")
  endif()
  string(APPEND ilbert_end_to_end_in "[#${f}]")
  string(APPEND ilbert_end_to_end_out "~[#${f}]")
endforeach()
add_test(NAME unit COMMAND ilbert_unit_tests "-#" "${ilbert_end_to_end_out}" --order rand --rng-seed 1)
add_test(NAME unit_end_to_end COMMAND ilbert_unit_tests "-#" "${ilbert_end_to_end_in}" --order rand --rng-seed 1)
set_tests_properties(unit unit_end_to_end PROPERTIES TIMEOUT 1200)
# `ilbert run pipelines/trash_disposal_rgbd.yaml` renders and extracts some
# 600 frames: its own entry (hidden tag), so ctest -j runs it beside the rest.
add_test(NAME rgbd_run COMMAND ilbert_unit_tests "[rgbd_run]")
set_tests_properties(rgbd_run PROPERTIES TIMEOUT 1200 COST 1000  # start it first
  FIXTURES_SETUP rgbd_model)  # leaves its model in test-output/rgbd_run for btcpp_equivalence_rgbd

add_subdirectory(fixtures)

add_test(NAME out_of_tree_plugin COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree/run.sh ${PROJECT_BINARY_DIR})
set_tests_properties(out_of_tree_plugin PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# The learned tree inside BehaviorTree.CPP 4 (ilbert_btcpp): both runtimes on
# the same feature sequences. `make test` builds the vendored BT.CPP release
# into a local prefix first (cmake/build_btcpp.sh); without it, skipped.
if(ILBERT_HAVE_BTCPP)
  add_executable(ilbert_btcpp_tests unit/main.cpp btcpp/btcpp_rig.cpp btcpp/test_equivalence.cpp btcpp/test_roundtrip.cpp btcpp/test_edited.cpp
    btcpp/test_adapter.cpp btcpp/test_subtrees.cpp
    support/test_util.cpp)
  target_include_directories(ilbert_btcpp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/btcpp)
  target_link_libraries(ilbert_btcpp_tests PRIVATE ilbert_kernel ilbert_btcpp Catch2::Catch2 spdlog::spdlog)
  target_compile_definitions(ilbert_btcpp_tests PRIVATE
    ILBERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ILBERT_BINARY_DIR="${PROJECT_BINARY_DIR}"
    ILBERT_CLI="$<TARGET_FILE:ilbert_cli>"
    ILBERT_PLUGIN_DIR="${ILBERT_PLUGIN_OUTPUT_DIR}")
  add_dependencies(ilbert_btcpp_tests ilbert_cli)
  add_test(NAME btcpp_equivalence COMMAND ilbert_btcpp_tests "~[btcpp_rgbd]")
  set_tests_properties(btcpp_equivalence PROPERTIES TIMEOUT 600)
  # The RGB-D pipeline's tree is the one rgbd_run learned from rendered frames.
  add_test(NAME btcpp_equivalence_rgbd COMMAND ilbert_btcpp_tests "[btcpp_rgbd]")
  set_tests_properties(btcpp_equivalence_rgbd PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED rgbd_model)
  # docs/btcpp.md's example built against the installed package and run on
  # four learned trees (its own folder under test-output, so ccache hits).
  add_test(NAME btcpp_doc_example
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/btcpp/doc_example.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(btcpp_doc_example PROPERTIES TIMEOUT 600)
else()
  add_test(NAME btcpp_equivalence COMMAND ${CMAKE_COMMAND} -E echo
    "SKIPPED: BehaviorTree.CPP 4 is not installed (make test builds it from its release tarball when that is present; see docs/btcpp.md)")
  set_tests_properties(btcpp_equivalence PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED")
endif()

# Browser tests of `ilbert serve` (tests/web, docs/web.md): node's test
# runner with Playwright driving Debian's Chromium; `make test` installs both
# (make web-setup) before ctest runs.
add_test(NAME web_browser
  COMMAND node --test --test-concurrency=1 scenario.test.mjs security.test.mjs live.test.mjs load.test.mjs capture.test.mjs
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/web)
# Serial: the latency and frame-rate figures it prints are the page's, not
# those of a machine busy with the other tests.
set_tests_properties(web_browser PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE ENVIRONMENT
  "ILBERT_CLI=$<TARGET_FILE:ilbert_cli>;ILBERT_SOURCE_DIR=${PROJECT_SOURCE_DIR};ILBERT_WEB_SHOTS=${PROJECT_BINARY_DIR}/web_screenshots")
