# opencv_ml_window: the paper's action classifier (§3.1, §4.3.1) over a rolling
# window of frames, with a sequence decoder on top. The algorithms live in
# segmentation_core (unit-tested and benchmarked directly); plugin.cpp is the
# thin adapter.
add_library(segmentation_core STATIC window.cpp classifiers.cpp knn.cpp decoder.cpp window_segmenter.cpp)
# knn.cpp ranks neighbours by OpenCV's own float sums: no fused multiply-adds.
set_source_files_properties(knn.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_link_libraries(segmentation_core PUBLIC ilbert_kernel ${OpenCV_LIBS} ${CMAKE_DL_LIBS})
target_include_directories(segmentation_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
ilbert_add_plugin(opencv_ml_window SOURCES plugin.cpp LIBRARIES segmentation_core
                  CONFORMANCE ${PROJECT_SOURCE_DIR}/pipelines/trash_disposal_classifier.yaml)
