// Leave-one-participant-out cross-validation of the segmenter (paper §4.3.1).
#include "ilbert/segmentation_eval.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "folds.hpp"
#include "ilbert/features.hpp"

namespace ilbert {

namespace fs = std::filesystem;

std::vector<LabelledDemo> load_labelled_demos(Session& session, const std::string& dir,
                                              Progress& progress) {
  const Pipeline& p = session.pipeline();
  const std::vector<std::string> entities = p.entity_names();
  FeatureComputer classifier(classifier_feature_specs(p), entities, session.world());
  if (classifier.size() == 0)
    throw InputError(SourceLocation{p.file.string()},
                     "the pipeline declares no classifier features (`use: classifier` or `both`)");
  const auto dirs = find_recordings(dir);
  if (dirs.empty()) throw InputError(SourceLocation{dir}, "no recordings (meta.yaml) here");
  std::vector<LabelledDemo> out;
  NoProgress quiet;
  for (const auto& d : dirs) {
    Recording r = Recording::load(d);
    if (!r.labels)
      throw InputError(SourceLocation{(d / "labels.csv").string()},
                       "recording has no labels.csv: training and evaluation need labels");
    LabelledDemo demo;
    demo.id = r.id();
    demo.series.participant = r.meta.participant;
    demo.series.features = classifier.compute(session.extractor().extract(r, entities, quiet));
    demo.series.labels = *r.labels;
    out.push_back(std::move(demo));
    progress.update("recordings read", static_cast<long>(out.size()),
                    static_cast<long>(dirs.size()));
  }
  return out;
}

YAML::Node untrained_model_file() {
  YAML::Node empty("");
  empty.SetTag("!");  // the YAML core schema reads an untagged empty scalar as null
  return empty;
}

PluginPtr<Segmenter> make_trainable_segmenter(const Pipeline& p, const PluginRegistry& registry,
                                              const YAML::Node& overrides) {
  const StageSpec* stage = p.stage("segmenter");
  if (!stage)
    throw InputError(SourceLocation{p.file.string()}, "the pipeline declares no stages.segmenter");
  const PluginContext ctx = stage_context(p, "segmenter", stage);
  // Only the overrides the plugin takes: a segmenter without a `classifier`
  // param should fail as "not trainable", not on an unknown key.
  YAML::Node taken;
  if (const PluginInfo* info = registry.find(stage->plugin)) {
    const auto schema = nlohmann::json::parse(info->params_schema, nullptr, false);
    for (const auto& kv : overrides) {
      const std::string key = kv.first.as<std::string>();
      if (schema.is_object() && schema.contains("properties") && schema["properties"].contains(key))
        taken[key] = kv.second;
    }
  }
  auto segmenter = registry.create<Segmenter>(stage->plugin, merge_yaml(stage->params, taken), ctx);
  if (!segmenter->trainable())
    throw InputError(stage->where, "segmenter '" + stage->plugin +
                                       "' is not trainable (use a pipeline whose segmenter is, "
                                       "e.g. opencv_ml_window)");
  return segmenter;
}

FrameScores frame_scores(const Confusion& c) {
  const size_t k = c.size();
  long total = 0, correct = 0;
  std::vector<long> support(k, 0), predicted(k, 0);
  for (size_t t = 0; t < k; ++t)
    for (size_t q = 0; q < k; ++q) {
      total += c[t][q];
      support[t] += c[t][q];
      predicted[q] += c[t][q];
      if (t == q) correct += c[t][q];
    }
  FrameScores s;
  if (total == 0) return s;
  s.accuracy = static_cast<double>(correct) / total;
  // scikit-learn's average="weighted": per-class scores weighted by support.
  for (size_t i = 0; i < k; ++i) {
    if (support[i] == 0) continue;
    const double precision = predicted[i] ? static_cast<double>(c[i][i]) / predicted[i] : 0.0;
    const double recall = static_cast<double>(c[i][i]) / support[i];
    const double f1 = precision + recall > 0 ? 2 * precision * recall / (precision + recall) : 0.0;
    const double w = static_cast<double>(support[i]) / total;
    s.precision += w * precision;
    s.recall += w * recall;
    s.f1 += w * f1;
  }
  return s;
}

namespace {

std::string idle_class_of(const Pipeline& p) {
  const StageSpec* stage = p.stage("segmenter");
  if (stage && stage->params && stage->params["idle_class"])
    return stage->params["idle_class"].as<std::string>();
  return "nothing";
}

std::vector<int> labels_of(const Segmentation& s, int frames,
                           const std::vector<std::string>& classes, int idle) {
  std::vector<int> out(frames, idle);
  for (const auto& seg : s) {
    auto it = std::find(classes.begin(), classes.end(), seg.action);
    const int c = it == classes.end() ? idle : static_cast<int>(it - classes.begin());
    for (int f = std::max(0, seg.first); f <= std::min(frames - 1, seg.last); ++f) out[f] = c;
  }
  return out;
}

void add(Confusion& c, const std::vector<int>& truth, const std::vector<int>& predicted) {
  for (size_t f = 0; f < truth.size(); ++f) ++c[truth[f]][predicted[f]];
}

void accumulate(FrameScores& sum, const FrameScores& s) {
  sum.accuracy += s.accuracy;
  sum.f1 += s.f1;
  sum.precision += s.precision;
  sum.recall += s.recall;
}

void divide(FrameScores& s, double n) {
  s.accuracy /= n;
  s.f1 /= n;
  s.precision /= n;
  s.recall /= n;
}

}  // namespace

FoldData fold_data(const Pipeline& p, const std::vector<LabelledDemo>& demos) {
  FoldData d;
  for (const auto& a : p.actions) d.classes.push_back(a.name);
  const std::string idle_name = idle_class_of(p);
  if (std::find(d.classes.begin(), d.classes.end(), idle_name) == d.classes.end())
    d.classes.push_back(idle_name);
  d.idle = static_cast<int>(std::find(d.classes.begin(), d.classes.end(), idle_name) -
                            d.classes.begin());
  for (const auto& demo : demos) {
    if (std::find(d.participants.begin(), d.participants.end(), demo.series.participant) ==
        d.participants.end())
      d.participants.push_back(demo.series.participant);
    d.truth.push_back(
        labels_of(demo.series.labels, demo.series.features.frames(), d.classes, d.idle));
    Segmentation actions;
    for (const auto& s : demo.series.labels)
      if (s.action != idle_name) actions.push_back(s);
    d.truth_sequence.push_back(action_sequence(actions));
  }
  return d;
}

FoldEvaluation evaluate_fold(const Pipeline& p, const PluginRegistry& registry,
                             const std::vector<LabelledDemo>& demos, const FoldData& data,
                             const std::string& model, const std::string& held_out, int train_demos,
                             const fs::path& model_file) {
  const size_t k = data.classes.size();
  FoldEvaluation fold;
  fold.train = fold.test = fold.decoded = Confusion(k, std::vector<long>(k, 0));
  std::vector<LabelledSeries> training;
  std::map<std::string, int> used;  // training participant -> demos in the train columns
  std::vector<size_t> train_columns;
  for (size_t i = 0; i < demos.size(); ++i) {
    if (demos[i].series.participant == held_out) continue;
    training.push_back(demos[i].series);
    if (used[demos[i].series.participant]++ < train_demos) train_columns.push_back(i);
  }
  YAML::Node overrides;
  overrides["classifier"] = model;
  overrides["model_file"] = untrained_model_file();
  overrides["decoder"] = "viterbi";
  auto decoded = make_trainable_segmenter(p, registry, overrides);
  const auto started = std::chrono::steady_clock::now();
  decoded->train(training);
  fold.train_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  decoded->save(model_file);
  overrides["decoder"] = "argmax";
  auto argmax = make_trainable_segmenter(p, registry, overrides);
  argmax->load(model_file);

  for (size_t i : train_columns) {
    Recording r;
    r.dir = demos[i].id;
    const auto& f = demos[i].series.features;
    add(fold.train, data.truth[i],
        labels_of(argmax->segment(f, r), f.frames(), data.classes, data.idle));
  }
  for (size_t i = 0; i < demos.size(); ++i) {
    if (demos[i].series.participant != held_out) continue;
    Recording r;
    r.dir = demos[i].id;
    const auto& f = demos[i].series.features;
    Segmentation by_argmax = argmax->segment(f, r);
    Segmentation by_decoder = decoded->segment(f, r);
    add(fold.test, data.truth[i], labels_of(by_argmax, f.frames(), data.classes, data.idle));
    add(fold.decoded, data.truth[i], labels_of(by_decoder, f.frames(), data.classes, data.idle));
    ++fold.demos;
    fold.exact_argmax += action_sequence(by_argmax) == data.truth_sequence[i];
    fold.exact_decoded += action_sequence(by_decoder) == data.truth_sequence[i];
    fold.held_out.push_back(i);
    fold.by_argmax.push_back(std::move(by_argmax));
    fold.by_decoder.push_back(std::move(by_decoder));
  }
  std::error_code ec;
  fs::remove(model_file, ec);
  return fold;
}

Evaluation evaluate_segmentation(const Pipeline& p, const PluginRegistry& registry,
                                 const std::vector<LabelledDemo>& demos, const EvalOptions& options,
                                 Progress& progress) {
  Evaluation e;
  const FoldData data = fold_data(p, demos);
  e.classes = data.classes;
  const size_t k = e.classes.size();
  for (const auto& d : demos) e.frames += d.series.features.frames();
  if (data.participants.size() < 2)
    throw InputError("eval segmentation: leave-one-participant-out needs at least 2 participants");
  e.participants = static_cast<int>(data.participants.size());
  e.demonstrations = static_cast<int>(demos.size());
  fs::create_directories(options.scratch);
  const fs::path fold_model = options.scratch / "fold_model.yml";
  const long steps = static_cast<long>(options.models.size() * data.participants.size());
  long step = 0;
  for (const auto& model : options.models) {
    ModelEvaluation m;
    m.model = model;
    m.confusion_argmax = m.confusion_decoded = Confusion(k, std::vector<long>(k, 0));
    int exact_argmax = 0, exact_decoded = 0, people_argmax = 0, people_decoded = 0;
    for (const auto& held_out : data.participants) {
      const FoldEvaluation fold =
          evaluate_fold(p, registry, demos, data, model, held_out, options.train_demos, fold_model);
      m.train_seconds += fold.train_seconds;
      exact_argmax += fold.exact_argmax;
      exact_decoded += fold.exact_decoded;
      people_argmax += fold.exact_argmax == fold.demos;
      people_decoded += fold.exact_decoded == fold.demos;
      accumulate(m.train, frame_scores(fold.train));
      accumulate(m.test, frame_scores(fold.test));
      accumulate(m.test_decoded, frame_scores(fold.decoded));
      for (size_t t = 0; t < k; ++t)
        for (size_t q = 0; q < k; ++q) {
          m.confusion_argmax[t][q] += fold.test[t][q];
          m.confusion_decoded[t][q] += fold.decoded[t][q];
        }
      progress.update("folds (" + model + ")", ++step, steps);
    }
    const double folds = static_cast<double>(data.participants.size());
    divide(m.train, folds);
    divide(m.test, folds);
    divide(m.test_decoded, folds);
    m.train_seconds /= folds;
    m.exact_argmax = static_cast<double>(exact_argmax) / demos.size();
    m.exact_decoded = static_cast<double>(exact_decoded) / demos.size();
    m.participants_argmax = people_argmax / folds;
    m.participants_decoded = people_decoded / folds;
    e.models.push_back(std::move(m));
  }
  return e;
}

std::string to_markdown(const Evaluation& e) {
  std::ostringstream s;
  s << "Leave-one-participant-out over " << e.participants << " participants, " << e.demonstrations
    << " demonstrations, " << e.frames << " frames\n\n"
    << "| Model | Acc. train | Acc. test | F1 train | F1 test | Precision | Recall | F1 test "
       "(decoded) | Exact seq. argmax | Exact seq. decoded | Participants argmax | Participants "
       "decoded | Decoder gain F1 | Decoder gain exact seq. | Train s/fold |\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  char buf[512];
  for (const auto& m : e.models) {
    std::snprintf(buf, sizeof buf,
                  "| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | "
                  "%.3f | %+.3f | %+.3f | %.2f |\n",
                  m.model.c_str(), m.train.accuracy, m.test.accuracy, m.train.f1, m.test.f1,
                  m.test.precision, m.test.recall, m.test_decoded.f1, m.exact_argmax,
                  m.exact_decoded, m.participants_argmax, m.participants_decoded,
                  m.test_decoded.f1 - m.test.f1, m.exact_decoded - m.exact_argmax, m.train_seconds);
    s << buf;
  }
  return s.str();
}

std::string confusion_svg(const Confusion& c, const std::vector<std::string>& classes,
                          const std::string& title) {
  const int k = static_cast<int>(classes.size());
  const int cell = 44, left = 150, top = 50, bottom = 130;
  const int width = left + k * cell + 20, height = top + k * cell + bottom;
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << left << "\" y=\"20\" font-size=\"13\">" << title << "</text>\n"
    << "<text x=\"" << left
    << "\" y=\"38\">rows: true class, columns: predicted (share of the "
       "row)</text>\n";
  for (int t = 0; t < k; ++t) {
    long row = 0;
    for (int q = 0; q < k; ++q) row += c[t][q];
    s << "<text x=\"" << left - 6 << "\" y=\"" << top + t * cell + cell / 2 + 4
      << "\" text-anchor=\"end\">" << classes[t] << "</text>\n";
    for (int q = 0; q < k; ++q) {
      const double v = row ? static_cast<double>(c[t][q]) / row : 0.0;
      const int shade = static_cast<int>(255 - 200 * v);
      const int x = left + q * cell, y = top + t * cell;
      s << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << cell << "\" height=\"" << cell
        << "\" fill=\"rgb(" << shade << "," << shade << ",255)\" stroke=\"#ccc\"/>\n";
      char num[16];
      std::snprintf(num, sizeof num, "%.2f", v);
      s << "<text x=\"" << x + cell / 2 << "\" y=\"" << y + cell / 2 + 4
        << "\" text-anchor=\"middle\" fill=\"" << (v > 0.6 ? "white" : "black") << "\">" << num
        << "</text>\n";
    }
  }
  for (int q = 0; q < k; ++q) {
    const int x = left + q * cell + cell / 2, y = top + k * cell + 8;
    s << "<text x=\"" << x << "\" y=\"" << y << "\" text-anchor=\"end\" transform=\"rotate(-60 "
      << x << " " << y << ")\">" << classes[q] << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace ilbert
