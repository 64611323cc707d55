# ilbert_btcpp: the learned tree's node types for BehaviorTree.CPP 4
# applications (docs/btcpp.md). Built only where BT.CPP 4 is installed
# (`make test` builds the vendored release into a local prefix when it can).
# A package of its own: ilbert's build adds it, an application can
# add_subdirectory() it or configure it alone (cmake -S framework/btcpp), and
# both install it with a CMake package config:
#   find_package(ilbert_btcpp 1 REQUIRED)
#   target_link_libraries(app PRIVATE ilbert_btcpp::ilbert_btcpp)
# The build tree works too: ilbert_btcpp_DIR=BUILD/framework/btcpp.
cmake_minimum_required(VERSION 3.22)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(ilbert_btcpp VERSION 1.0.0 LANGUAGES CXX)
endif()
set(ILBERT_BTCPP_VERSION 1.0.0)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# BT.CPP installs no version file: find it, then require its 4.x header.
find_package(behaviortree_cpp QUIET)
if(behaviortree_cpp_FOUND)
  get_target_property(btcpp_includes BT::behaviortree_cpp INTERFACE_INCLUDE_DIRECTORIES)
  find_file(btcpp_v4_header behaviortree_cpp/bt_factory.h PATHS ${btcpp_includes} NO_DEFAULT_PATH)
  if(NOT btcpp_v4_header)
    set(behaviortree_cpp_FOUND OFF)
  endif()
endif()
if(NOT behaviortree_cpp_FOUND)
  message(STATUS "BehaviorTree.CPP 4 not found: ilbert_btcpp and its tests are not built")
  set(ILBERT_HAVE_BTCPP OFF PARENT_SCOPE)
  return()
endif()
message(STATUS "BehaviorTree.CPP 4 (${behaviortree_cpp_DIR}): building ilbert_btcpp")
if(NOT CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set(ILBERT_HAVE_BTCPP ON PARENT_SCOPE)
endif()

add_library(ilbert_btcpp SHARED src/nodes.cpp src/skill.cpp src/pose_features.cpp)
add_library(ilbert_btcpp::ilbert_btcpp ALIAS ilbert_btcpp)
# BT.CPP 4's headers need C++17; the application's standard may be higher.
target_compile_features(ilbert_btcpp PUBLIC cxx_std_17)
set_target_properties(ilbert_btcpp PROPERTIES
  VERSION ${ILBERT_BTCPP_VERSION} SOVERSION 1 EXPORT_NAME ilbert_btcpp
  # BT.CPP's local prefix is found by its absolute folder once installed.
  INSTALL_RPATH_USE_LINK_PATH ON)
target_include_directories(ilbert_btcpp PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ilbert_btcpp PUBLIC BT::behaviortree_cpp)

set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/ilbert_btcpp)
install(TARGETS ilbert_btcpp EXPORT ilbert_btcppTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/ilbert_btcpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT ilbert_btcppTargets NAMESPACE ilbert_btcpp:: DESTINATION ${config_dir})
# The same config serves the build tree (beside export()'s targets file) and
# the install (beside install(EXPORT)'s). It looks for BT.CPP where this
# build found it first, then wherever CMAKE_PREFIX_PATH says.
set(ILBERT_BTCPP_BTCPP_DIR ${behaviortree_cpp_DIR})
configure_package_config_file(cmake/ilbert_btcppConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/ilbert_btcppConfig.cmake INSTALL_DESTINATION ${config_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ilbert_btcppConfigVersion.cmake
  VERSION ${ILBERT_BTCPP_VERSION} COMPATIBILITY SameMajorVersion)
export(EXPORT ilbert_btcppTargets NAMESPACE ilbert_btcpp::
  FILE ${CMAKE_CURRENT_BINARY_DIR}/ilbert_btcppTargets.cmake)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ilbert_btcppConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/ilbert_btcppConfigVersion.cmake DESTINATION ${config_dir})
