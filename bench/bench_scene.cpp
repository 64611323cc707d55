// The web pages' picture of the scene (framework/web/scene_view.hpp, issue
// 27): what the run thread pays to hand a tick's poses over
// (BM_ScenePictureUpdate), what a page's request costs when the state moved
// (render, labels and PNG at 480x360: BM_ScenePictureNewState) and when it
// did not (the cached bytes: BM_ScenePictureCached). Trash pipeline, the
// hand moving across the table.
#include <benchmark/benchmark.h>

#include "ilbert/pipeline.hpp"
#include "ilbert/world.hpp"
#include "scene_view.hpp"

using namespace ilbert;

namespace {

struct TrashScene {
  Pipeline pipeline = load_pipeline(
      std::filesystem::path(ILBERT_SOURCE_DIR) / "pipelines/trash_disposal.yaml", nullptr);
  World world = World::load(pipeline.world);
  web::Words words{pipeline};
  web::SceneView view{world, pipeline, words};
  PoseFrame frame;
  int hand = pipeline.entity_index("hand.wrist");

  TrashScene() {
    frame.entities = pipeline.entity_names();
    for (const auto& name : frame.entities) {
      Pose p;
      if (const WorldEntity* e = world.find(name)) p = e->initial;
      if (!p.valid()) p.position = {0.3, 0.3, 0.3};
      frame.poses.push_back(p);
    }
  }
  /// The state of tick `k`: the hand a millimetre further along.
  void step(long k) {
    frame.poses[static_cast<std::size_t>(hand)].position = {0.3, 0.3 - 0.001 * (k % 500), 0.3};
    view.update(k, frame);
  }
};

void BM_ScenePictureUpdate(benchmark::State& state) {
  TrashScene s;
  long k = 0;
  for (auto _ : state) s.step(++k);
}
BENCHMARK(BM_ScenePictureUpdate);

void BM_ScenePictureNewState(benchmark::State& state) {
  TrashScene s;
  long k = 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    s.step(++k);
    bytes = s.view.picture().png.size();
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["png_kb"] = static_cast<double>(bytes) / 1024.0;
}
BENCHMARK(BM_ScenePictureNewState)->Unit(benchmark::kMillisecond);

void BM_ScenePictureCached(benchmark::State& state) {
  TrashScene s;
  s.step(1);
  s.view.picture();
  for (auto _ : state) benchmark::DoNotOptimize(s.view.picture().png.size());
}
BENCHMARK(BM_ScenePictureCached);

}  // namespace
