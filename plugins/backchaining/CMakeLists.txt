# The paper's Algorithm 2 as a plain library (unit-tested directly) and the
# thin plugin adapter around it.
add_library(backchaining_core STATIC backchaining.cpp prune_and_grow.cpp)
target_link_libraries(backchaining_core PUBLIC ilbert_kernel)
target_include_directories(backchaining_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
ilbert_add_plugin(backchaining SOURCES plugin.cpp LIBRARIES backchaining_core spdlog::spdlog
                  CONFORMANCE ${PROJECT_SOURCE_DIR}/pipelines/trash_disposal.yaml)
