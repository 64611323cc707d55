// Segmentation speed (`make bench`, issue 6): training opencv_ml_window on
// the 22-participant synthetic pilot cohort (paper §4.3.1) and inference in
// frames per second (window + classifier + decoder). Target: the SVM (poly
// 3) at >= 3,000 frames/s, 100x the camera's 30 fps.
#include <benchmark/benchmark.h>

#include "ilbert/features.hpp"
#include "ilbert/pipeline.hpp"
#include "opencv_ml_window/window_segmenter.hpp"
#include "tabletop_common/demonstrator.hpp"

using namespace ilbert;
using namespace ilbert::segmentation;

namespace {

const Pipeline& classifier_pipeline() {
  static const Pipeline p = load_pipeline(
      std::filesystem::path(ILBERT_SOURCE_DIR) / "pipelines/trash_disposal_classifier.yaml",
      nullptr);
  return p;
}

std::vector<std::string> actions_of(const Pipeline& p) {
  std::vector<std::string> a;
  for (const auto& s : p.actions) a.push_back(s.name);
  return a;
}

/// The cohort of `eval segmentation` in docs/segmentation.md: 22 pilot
/// participants x 3 demonstrations, seed 2024, in memory.
const std::vector<LabelledSeries>& pilot_cohort() {
  static const std::vector<LabelledSeries> cohort = [] {
    const Pipeline& p = classifier_pipeline();
    const World world = World::load(p.world);
    tabletop::SyntheticDemos demos;
    demos.configure_with(YAML::Load("{}"), tabletop::SceneModel::from_world(world), p,
                         SourceLocation{});
    DemoRequest request;
    request.participants = 22;
    request.demos_per_participant = 3;
    request.seed = 2024;
    request.profile = "pilot";
    std::vector<std::string> entities;
    for (const auto& e : p.entities) entities.push_back(e.name);
    FeatureComputer features(classifier_feature_specs(p), entities, &world);
    std::vector<LabelledSeries> out;
    for (const auto& plan : demos.plan_cohort(request)) {
      const Recording r =
          demos.record(plan, tabletop::SyntheticDemos::demo_seed(request.seed, plan));
      out.push_back({r.meta.participant, features.compute(*r.poses), *r.labels});
    }
    return out;
  }();
  return cohort;
}

long frames_of(const std::vector<LabelledSeries>& c) {
  long n = 0;
  for (const auto& s : c) n += s.features.frames();
  return n;
}

// Arg: the model kind (index in model_kind_names()).
void BM_SegmenterTrain(benchmark::State& state) {
  const auto& cohort = pilot_cohort();
  SegmenterConfig c;
  c.model.kind = static_cast<ModelKind>(state.range(0));
  for (auto _ : state) {
    WindowSegmenter s(c);
    const TrainingSummary summary = s.train(cohort, actions_of(classifier_pipeline()));
    benchmark::DoNotOptimize(summary.balanced_frames);
  }
  state.SetLabel(model_kind_name(c.model.kind));
  state.counters["frames"] = static_cast<double>(frames_of(cohort));
}

// Args: the model kind, decoder (0 argmax, 1 viterbi).
void BM_SegmenterInference(benchmark::State& state) {
  const auto& cohort = pilot_cohort();
  SegmenterConfig c;
  c.model.kind = static_cast<ModelKind>(state.range(0));
  c.decoder = state.range(1) ? Decoder::Viterbi : Decoder::Argmax;
  WindowSegmenter s(c);
  s.train(cohort, actions_of(classifier_pipeline()));
  long frames = 0;
  std::size_t next = 0;
  for (auto _ : state) {
    const auto& demo = cohort[next++ % cohort.size()];
    Segmentation seg = s.segment(demo.features, "bench");
    benchmark::DoNotOptimize(seg.data());
    frames += demo.features.frames();
  }
  state.SetLabel(model_kind_name(c.model.kind) + (state.range(1) ? " + viterbi" : " argmax"));
  state.counters["frames_per_second"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_SegmenterTrain)
    ->Arg(static_cast<int>(ModelKind::SvmPoly3))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_SegmenterInference)
    ->ArgsProduct({{static_cast<int>(ModelKind::SvmPoly3)}, {0, 1}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SegmenterInference)
    ->ArgsProduct({{static_cast<int>(ModelKind::LogisticRegression),
                    static_cast<int>(ModelKind::Perceptron), static_cast<int>(ModelKind::LinearSvm),
                    static_cast<int>(ModelKind::Knn), static_cast<int>(ModelKind::DecisionTree),
                    static_cast<int>(ModelKind::RandomForest), static_cast<int>(ModelKind::Mlp)},
                   {1}})
    ->Unit(benchmark::kMillisecond);
