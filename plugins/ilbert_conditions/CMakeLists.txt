# The paper's Algorithm 1 as a plain library (unit-tested directly) and the
# thin plugin adapter around it.
add_library(ilbert_conditions_core STATIC condition_learning.cpp goal_and_checks.cpp ranges.cpp)
target_link_libraries(ilbert_conditions_core PUBLIC ilbert_kernel)
target_include_directories(ilbert_conditions_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
ilbert_add_plugin(ilbert_conditions SOURCES plugin.cpp LIBRARIES ilbert_conditions_core spdlog::spdlog
                  CONFORMANCE ${PROJECT_SOURCE_DIR}/pipelines/trash_disposal.yaml)
