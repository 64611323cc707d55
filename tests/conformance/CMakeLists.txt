# The plugin conformance kit: one executable that loads a plugin library and
# runs the contract tests of its kind. Registered per plugin by
# ilbert_add_plugin(... CONFORMANCE pipeline.yaml) or ilbert_add_conformance_test().
file(GLOB kit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(ilbert_conformance ${kit_sources})
target_link_libraries(ilbert_conformance PRIVATE ilbert_kernel Catch2::Catch2)
set_target_properties(ilbert_conformance PROPERTIES EXPORT_NAME conformance)
install(TARGETS ilbert_conformance EXPORT ilbertTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
