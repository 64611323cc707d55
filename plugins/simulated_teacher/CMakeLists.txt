ilbert_add_plugin(simulated_teacher SOURCES simulated_teacher.cpp
                  CONFORMANCE ${PROJECT_SOURCE_DIR}/pipelines/trash_disposal.yaml)
