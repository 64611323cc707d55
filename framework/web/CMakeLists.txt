# The web interface of `ilbert serve` (docs/web.md): an HTTP server library
# over the kernel (the CLI only parses arguments), and its pages, copied
# beside the executable (build: share/ilbert/web) and installed there.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)
add_library(ilbert_web STATIC event_hub.cpp front_door.cpp json_body.cpp request_guard.cpp web_demos.cpp words.cpp
  web_server.cpp web_session.cpp scene_view.cpp)
target_include_directories(ilbert_web PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# core/fault.hpp: the kill points of the crash tests
target_include_directories(ilbert_web PRIVATE ${PROJECT_SOURCE_DIR}/framework/src)
target_link_libraries(ilbert_web
  PUBLIC ilbert_kernel ilbert_scene nlohmann_json::nlohmann_json
  # the scene picture (scene_view.hpp): rendered, then encoded as PNG
  PRIVATE opencv_imgcodecs PkgConfig::HTTPLIB spdlog::spdlog fmt::fmt Threads::Threads)
set_target_properties(ilbert_web PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_custom_target(ilbert_web_assets ALL
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/assets
          ${PROJECT_BINARY_DIR}/share/ilbert/web
  COMMENT "web pages -> share/ilbert/web")
install(DIRECTORY assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ilbert/web)
