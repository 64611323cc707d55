# libilbert_scene: the pinhole RGB-D renderer of a world
# (ilbert/scene_renderer.hpp). Its own library because it links OpenCV and
# the kernel does not: the RGB-D plugins and the web server link it.
add_library(ilbert_scene STATIC scene_renderer.cpp camera.cpp)
target_link_libraries(ilbert_scene PUBLIC ilbert_kernel opencv_core opencv_imgproc)
target_include_directories(ilbert_scene PUBLIC ${OpenCV_INCLUDE_DIRS})
set_target_properties(ilbert_scene PROPERTIES POSITION_INDEPENDENT_CODE ON)
