# Discrete dynamical movement primitives (Ijspeert et al. 2013) as a plain
# library (unit-tested and benchmarked directly) and the thin motion_learner
# plugin around it.
add_library(dmp_core STATIC dmp.cpp)
target_link_libraries(dmp_core PUBLIC ilbert_kernel)
target_include_directories(dmp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
set_target_properties(dmp_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
ilbert_add_plugin(dmp SOURCES plugin.cpp LIBRARIES dmp_core
                  CONFORMANCE ${PROJECT_SOURCE_DIR}/pipelines/trash_disposal.yaml)
