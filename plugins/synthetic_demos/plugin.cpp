// The synthetic human demonstrators as a plugin: the class and its params
// declaration live in tabletop_common (tabletop_common/demonstrator.hpp).
#include "tabletop_common/demonstrator.hpp"

ILBERT_REGISTER_PLUGIN_PARAMS(ilbert::tabletop::SyntheticDemos, "synthetic_demos", "1.0.0",
                              ilbert::tabletop::synthetic_demos_params())
