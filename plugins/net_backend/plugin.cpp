// net_backend as a plugin: the class lives in client.hpp, shared with the tests.
#include "net_backend/client.hpp"

ILBERT_REGISTER_PLUGIN_PARAMS(ilbert::net::NetBackend, "net_backend", "1.0.0",
                              ilbert::net::net_backend_params())
