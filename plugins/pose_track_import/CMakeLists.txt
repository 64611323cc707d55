ilbert_add_plugin(pose_track_import SOURCES pose_track_import.cpp CONFORMANCE ${PROJECT_SOURCE_DIR}/tests/conformance/pipelines/minimal.yaml)
