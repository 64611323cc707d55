# ilbert_add_plugin(NAME SOURCES src... [LIBRARIES libs...] [CONFORMANCE pipeline.yaml])
#
# Builds plugin NAME as a shared library libilbert_NAME.so that links the
# kernel. In the ilbert tree it lands in build/lib/ilbert/plugins and is
# installed beside the kernel; out of tree it lands in the caller's build dir
# (point ILBERT_PLUGIN_PATH there). CONFORMANCE registers the plugin
# conformance kit for its kind against the plugin, with the given pipeline as
# fixture (see tests/conformance/README.md).
function(ilbert_add_plugin NAME)
  cmake_parse_arguments(ARG "" "CONFORMANCE" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "ilbert_add_plugin(${NAME}): SOURCES is required")
  endif()
  add_library(ilbert_plugin_${NAME} MODULE ${ARG_SOURCES})
  set_target_properties(ilbert_plugin_${NAME} PROPERTIES
    OUTPUT_NAME ilbert_${NAME}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  if(TARGET ilbert_kernel)
    target_link_libraries(ilbert_plugin_${NAME} PRIVATE ilbert_kernel ${ARG_LIBRARIES})
    set_target_properties(ilbert_plugin_${NAME} PROPERTIES
      LIBRARY_OUTPUT_DIRECTORY ${ILBERT_PLUGIN_OUTPUT_DIR}
      INSTALL_RPATH "$ORIGIN/../..")  # LIBDIR/ilbert/plugins -> LIBDIR
    install(TARGETS ilbert_plugin_${NAME} LIBRARY DESTINATION ${ILBERT_PLUGIN_INSTALL_DIR})
    set_property(GLOBAL APPEND PROPERTY ILBERT_PLUGIN_TARGETS ilbert_plugin_${NAME})
  else()
    target_link_libraries(ilbert_plugin_${NAME} PRIVATE ilbert::kernel ${ARG_LIBRARIES})
  endif()
  if(ARG_CONFORMANCE)
    ilbert_add_conformance_test(${NAME} $<TARGET_FILE:ilbert_plugin_${NAME}> ${ARG_CONFORMANCE})
  endif()
endfunction()

# ilbert_add_conformance_test(NAME LIBRARY PIPELINE)
# Runs the conformance kit's contract tests for the plugin's kind against
# LIBRARY, configured from PIPELINE's stage that uses it.
function(ilbert_add_conformance_test NAME LIBRARY PIPELINE)
  if(TARGET ilbert_conformance)
    set(kit $<TARGET_FILE:ilbert_conformance>)
  elseif(TARGET ilbert::conformance)
    set(kit $<TARGET_FILE:ilbert::conformance>)
  else()
    return()
  endif()
  get_filename_component(pipeline_abs ${PIPELINE} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME conformance.${NAME}
    COMMAND ${kit} --plugin ${LIBRARY} --pipeline ${pipeline_abs})
endfunction()
