// The tabletop simulator backend as a plugin: the class and its params
// declaration live in tabletop_common (tabletop_common/sim_backend.hpp), shared with the tests.
#include "tabletop_common/sim_backend.hpp"

ILBERT_REGISTER_PLUGIN_PARAMS(ilbert::tabletop::SimTabletop, "sim_tabletop", "1.0.0",
                              ilbert::tabletop::sim_tabletop_params())
