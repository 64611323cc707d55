ilbert_add_plugin(sim_tabletop SOURCES plugin.cpp LIBRARIES tabletop_common
                  CONFORMANCE ${PROJECT_SOURCE_DIR}/pipelines/trash_disposal.yaml)
