# The kernel: core types, plugin loader, pipeline DSL, features, BT runtime,
# refinement engine. One shared library, libilbert.so; the CLI links it and
# the web server library (web/).
file(GLOB_RECURSE kernel_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# The pipeline and world schemas are compiled in, so the binary never looks
# for its own data files.
set(ILBERT_EMBEDDED_SCHEMAS "")
foreach(schema pipeline world)
  file(READ ${PROJECT_SOURCE_DIR}/schemas/${schema}.schema.json content)
  string(APPEND ILBERT_EMBEDDED_SCHEMAS
    "extern const char* const k_${schema}_schema;\nconst char* const k_${schema}_schema = R\"ILBERTSCHEMA(${content})ILBERTSCHEMA\";\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schemas/${schema}.schema.json)
endforeach()
configure_file(src/embedded_schemas.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_schemas.cpp @ONLY)

add_library(ilbert_kernel SHARED ${kernel_sources} ${CMAKE_CURRENT_BINARY_DIR}/embedded_schemas.cpp)
set_target_properties(ilbert_kernel PROPERTIES OUTPUT_NAME ilbert VERSION ${PROJECT_VERSION} SOVERSION 0
  INSTALL_RPATH "")
target_include_directories(ilbert_kernel PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(ilbert_kernel PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ilbert_kernel
  PUBLIC Eigen3::Eigen yaml-cpp
  PRIVATE fcl spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json valijson dl)
target_compile_definitions(ilbert_kernel PRIVATE
  ILBERT_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${ILBERT_PLUGIN_INSTALL_DIR}"
  ILBERT_VERSION="${PROJECT_VERSION}")
add_library(ilbert::kernel ALIAS ilbert_kernel)
# A missing symbol is a link error here, not a dlopen failure later.
# Clang links the sanitizer runtime into executables only (make fuzz); the
# kernel's references to it resolve there.
if(NOT (ILBERT_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang"))
  target_link_options(ilbert_kernel PRIVATE -Wl,--no-undefined)
endif()
set_target_properties(ilbert_kernel PROPERTIES EXPORT_NAME kernel)

add_subdirectory(scene)
add_subdirectory(web)
add_subdirectory(robot)

file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(ilbert_cli ${cli_sources})
set_target_properties(ilbert_cli PROPERTIES OUTPUT_NAME ilbert)
target_compile_definitions(ilbert_cli PRIVATE ILBERT_VERSION_STRING="${PROJECT_VERSION}")
target_link_libraries(ilbert_cli PRIVATE ilbert_kernel ilbert_web ilbert_robot CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)

install(TARGETS ilbert_kernel EXPORT ilbertTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS ilbert_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ilbert DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
