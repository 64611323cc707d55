# net_backend: the Backend that talks to a robot-side process over ZeroMQ
# (docs/robot-protocol.md). The protocol and the robot-side server (`ilbert
# serve-backend`) are the framework's robot library (framework/robot/); this
# folder holds the client.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)

add_library(net_backend_core STATIC client.cpp reply_reader.cpp)
target_include_directories(net_backend_core PUBLIC ${PROJECT_SOURCE_DIR}/plugins)
target_link_libraries(net_backend_core PUBLIC ilbert_kernel ilbert_robot PRIVATE PkgConfig::ZMQ nlohmann_json::nlohmann_json spdlog::spdlog)
set_target_properties(net_backend_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

ilbert_add_plugin(net_backend SOURCES plugin.cpp LIBRARIES net_backend_core)
