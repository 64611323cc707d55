ilbert_add_plugin(synthetic_demos SOURCES plugin.cpp LIBRARIES tabletop_common
                  CONFORMANCE ${PROJECT_SOURCE_DIR}/pipelines/trash_disposal.yaml)
