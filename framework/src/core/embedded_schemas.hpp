// The schemas compiled into the kernel (generated from schemas/*.schema.json).
#pragma once

namespace ilbert {
extern const char* const k_pipeline_schema;
extern const char* const k_world_schema;
}  // namespace ilbert
