ilbert_add_plugin(sim_tabletop SOURCES plugin.cpp LIBRARIES tabletop_common)
