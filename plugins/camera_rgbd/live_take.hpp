// A live take of camera_rgbd (DemoSource::start_take): frames captured on
// a thread of its own from Start until finish(), each written as it comes,
// the latest kept for the page's preview.
#pragma once

#include <memory>

#include "camera_stream.hpp"
#include "ilbert/demo_source.hpp"

namespace ilbert::camera {

/// Opens the sources now (a missing camera is an InputError at Start) and
/// starts capturing into `dir`.
std::unique_ptr<LiveTake> start_live_take(const CameraConfig& config,
                                          const std::filesystem::path& dir);

}  // namespace ilbert::camera
