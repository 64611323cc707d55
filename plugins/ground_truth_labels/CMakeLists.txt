ilbert_add_plugin(ground_truth_labels SOURCES ground_truth_labels.cpp CONFORMANCE ${PROJECT_SOURCE_DIR}/tests/conformance/pipelines/minimal.yaml)
