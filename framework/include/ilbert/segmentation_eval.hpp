// Leave-one-participant-out evaluation of a trainable segmenter (paper
// §4.3.1, Tables 1-2): the paper's per-frame columns, plus what decides
// whether a tree can be built (§4.3.2): the share of demonstrations whose
// action sequence is exactly right, and of participants with all of theirs
// right. Works through the Segmenter interface, so any trainable segmenter
// whose params take the overrides can be evaluated.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "ilbert/pipeline.hpp"
#include "ilbert/plugin_registry.hpp"
#include "ilbert/progress.hpp"
#include "ilbert/segmenter.hpp"
#include "ilbert/session.hpp"

namespace ilbert {

/// A labelled recording's classifier features.
struct LabelledDemo {
  std::string id;  // "<participant>_d<demo>"
  LabelledSeries series;
};

/// Classifier features and labels of every recording under `dir`. Throws
/// InputError for a recording without labels.csv.
std::vector<LabelledDemo> load_labelled_demos(Session& session, const std::string& dir,
                                              Progress& progress);

/// An empty `model_file` param (a quoted "" YAML scalar, not null): train
/// from scratch whatever model the pipeline ships.
YAML::Node untrained_model_file();

/// The pipeline's segmenter stage instantiated with `overrides` merged over
/// its params. Throws InputError if the stage is missing or not trainable.
PluginPtr<Segmenter> make_trainable_segmenter(const Pipeline& pipeline,
                                              const PluginRegistry& registry,
                                              const YAML::Node& overrides);

/// Frames x frames confusion counts [truth][prediction] over `classes`.
using Confusion = std::vector<std::vector<long>>;

struct FrameScores {
  double accuracy = 0, f1 = 0, precision = 0, recall = 0;  // support-weighted averages
};
FrameScores frame_scores(const Confusion& c);

struct ModelEvaluation {
  std::string model;
  FrameScores train, test;   // mean over folds, per-frame argmax (the paper's)
  FrameScores test_decoded;  // mean over folds, the configured decoder's frames
  double exact_argmax = 0;   // share of held-out demonstrations, sequence exactly right
  double exact_decoded = 0;
  double participants_argmax = 0;  // share of participants with every demonstration right
  double participants_decoded = 0;
  double train_seconds = 0;                       // mean per fold
  Confusion confusion_argmax, confusion_decoded;  // summed over the held-out folds
};

struct EvalOptions {
  std::vector<std::string> models;  // values of the segmenter's `classifier` param
  int train_demos = 1;              // per training participant, for the train columns
  std::filesystem::path scratch;    // folder for the fold's model file
};

struct Evaluation {
  std::vector<std::string> classes;  // pipeline actions + the idle class
  int participants = 0, demonstrations = 0;
  long frames = 0;
  std::vector<ModelEvaluation> models;
};

Evaluation evaluate_segmentation(const Pipeline& pipeline, const PluginRegistry& registry,
                                 const std::vector<LabelledDemo>& demos, const EvalOptions& options,
                                 Progress& progress);

/// The paper's table with the sequence columns, as Markdown (`eval
/// segmentation`'s report).
std::string to_markdown(const Evaluation& e);
/// Row-normalised confusion matrix (the paper's Figure 9A) as SVG.
std::string confusion_svg(const Confusion& c, const std::vector<std::string>& classes,
                          const std::string& title);

}  // namespace ilbert
