ilbert_add_plugin(recorded_demos SOURCES recorded_demos.cpp CONFORMANCE ${PROJECT_SOURCE_DIR}/tests/conformance/pipelines/minimal.yaml)
