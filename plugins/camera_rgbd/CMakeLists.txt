# camera_rgbd: demonstrations recorded from an OpenCV VideoCapture source (an
# OpenNI2 depth camera, a colour camera with an optional depth stream, or a
# video file / image sequence) into the recording folder format.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc videoio)
ilbert_add_plugin(camera_rgbd SOURCES camera_rgbd.cpp camera_stream.cpp live_take.cpp LIBRARIES opencv_core opencv_imgcodecs opencv_imgproc opencv_videoio spdlog::spdlog)
