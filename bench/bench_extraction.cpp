// Extraction from RGB-D frames (issue 7): frames per second of aruco_rgbd's
// per-frame work at 1280x720 on one core, against OpenCV's bare
// cv::aruco::detectMarkers (default parameters, whole frame) on the same
// frames. Targets: at least 30 fps, a per-frame time ratio of 0.5 or less.
// The frames are a rendered carry of the trash (the fastest stretch of a
// demonstration, 1/60 s shutter), so markers move and blur as in a demo.
#include <benchmark/benchmark.h>

#include <chrono>
#include <opencv2/core/utility.hpp>

#include "unit/aruco_rgbd_rig.hpp"

using namespace ilbert;

namespace {

struct Frames {
  test::RgbdRig rig{ILBERT_SOURCE_DIR};
  test::RgbdClip clip;
  Frames() {
    cv::setNumThreads(1);  // one core: OpenCV's own thread pool off
    clip = rig.clip(rig.demonstration(3), "move_to_trashcan", 20, 90, rgbd::RenderSettings{});
  }
};

const Frames& frames() {
  static const Frames f;
  return f;
}

// The extractor in its default (fast) settings over the clip in order; a new
// extractor at each pass so every pass starts with a whole-frame search.
void BM_ArucoRgbdExtraction(benchmark::State& state) {
  const Frames& f = frames();
  const int n = f.clip.truth.frames();
  auto extractor = std::make_unique<rgbd::MarkerExtractor>(
      f.rig.entities, f.rig.markers, f.rig.camera, rgbd::ExtractorSettings{}, &f.rig.world);
  int i = 0;
  for (auto _ : state) {
    if (i == n) {
      state.PauseTiming();
      extractor = std::make_unique<rgbd::MarkerExtractor>(
          f.rig.entities, f.rig.markers, f.rig.camera, rgbd::ExtractorSettings{}, &f.rig.world);
      i = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(extractor->process(f.clip.color[i], f.clip.depth[i]));
    ++i;
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ArucoRgbdExtraction)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_BareDetectMarkers(benchmark::State& state) {
  const Frames& f = frames();
  const int n = f.clip.truth.frames();
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(rgbd::detect_markers_bare(f.clip.color[i], f.rig.markers.dictionary));
    i = (i + 1) % n;
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BareDetectMarkers)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// Both on every frame, alternating, so machine load hits them alike: the
// ratio of the extractor's per-frame time to bare detection's.
void BM_ExtractionToBareRatio(benchmark::State& state) {
  const Frames& f = frames();
  using clock = std::chrono::steady_clock;
  double fast_s = 0, bare_s = 0;
  long frames_done = 0;
  for (auto _ : state) {
    rgbd::MarkerExtractor extractor(f.rig.entities, f.rig.markers, f.rig.camera,
                                    rgbd::ExtractorSettings{}, &f.rig.world);
    for (int i = 0; i < f.clip.truth.frames(); ++i) {
      const auto t0 = clock::now();
      benchmark::DoNotOptimize(extractor.process(f.clip.color[i], f.clip.depth[i]));
      const auto t1 = clock::now();
      benchmark::DoNotOptimize(
          rgbd::detect_markers_bare(f.clip.color[i], f.rig.markers.dictionary));
      const auto t2 = clock::now();
      fast_s += std::chrono::duration<double>(t1 - t0).count();
      bare_s += std::chrono::duration<double>(t2 - t1).count();
      ++frames_done;
    }
  }
  state.counters["extract_ms"] = 1000.0 * fast_s / static_cast<double>(frames_done);
  state.counters["bare_ms"] = 1000.0 * bare_s / static_cast<double>(frames_done);
  state.counters["ratio"] = fast_s / bare_s;
  state.counters["extract_fps"] = static_cast<double>(frames_done) / fast_s;
}
BENCHMARK(BM_ExtractionToBareRatio)->Unit(benchmark::kSecond)->Iterations(2);

}  // namespace
