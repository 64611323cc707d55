# Kinematics, falling objects and world state shared by the tabletop simulator
# backend (sim_tabletop) and the synthetic demonstrators (synthetic_demos).
# Static and position independent: linked into both plugins and the tests.
# humanlike.yaml (the humanlike cohort's distributions) is compiled in as a
# string, so the plugin needs no data file at run time.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/humanlike.yaml HUMANLIKE_YAML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS humanlike.yaml)
configure_file(humanlike_yaml.hpp.in
  ${CMAKE_CURRENT_BINARY_DIR}/generated/tabletop_common/humanlike_yaml.hpp @ONLY)
add_library(tabletop_common STATIC
  scene.cpp
  primitives.cpp
  sim_backend.cpp
  sim_facts.cpp
  demonstrator.cpp
  motion_model.cpp
  primitive_motion.cpp
  humanlike_motion.cpp
  humanlike_cohort.cpp
  camera_tracking.cpp
  profiles.cpp)
target_include_directories(tabletop_common PUBLIC ${PROJECT_SOURCE_DIR}/plugins)
target_include_directories(tabletop_common PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(tabletop_common PUBLIC ilbert_kernel)
set_target_properties(tabletop_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
