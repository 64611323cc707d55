# aruco_rgbd: object and hand poses from RGB-D frames (ArUco markers, depth
# correction, tracker fallback, moving average; paper §3.1), and the pinhole
# RGB-D renderer the synthetic_rgbd demo source and the tests use (the
# framework's SceneRenderer with the markers drawn on top). The
# algorithms live in aruco_rgbd_core so tests and benchmarks link them directly.
add_library(aruco_rgbd_core STATIC
  markers.cpp
  renderer.cpp
  marker_extractor.cpp
  recording_frames.cpp)
target_link_libraries(aruco_rgbd_core PUBLIC ilbert_kernel ilbert_scene ${OpenCV_LIBS} spdlog::spdlog)
target_include_directories(aruco_rgbd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
set_target_properties(aruco_rgbd_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
ilbert_add_plugin(aruco_rgbd SOURCES plugin.cpp LIBRARIES aruco_rgbd_core)
