// One leave-one-participant-out fold (segmentation_eval.cpp), shared by
// `eval segmentation` and the study's Tables 1-2 and Figure 7A (cohort.cpp),
// which keeps each fold's labels for the participant's trees.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "ilbert/segmentation_eval.hpp"

namespace ilbert {

/// What every fold shares: the classes (actions + idle), the participants in
/// order of appearance, each demonstration's true frame labels and sequence.
struct FoldData {
  std::vector<std::string> classes;
  int idle = 0;
  std::vector<std::string> participants;
  std::vector<std::vector<int>> truth;
  std::vector<std::vector<std::string>> truth_sequence;
};
FoldData fold_data(const Pipeline& pipeline, const std::vector<LabelledDemo>& demos);

/// One leave-one-participant-out fold: `model` trained on every participant
/// but `held_out` (through `model_file`, removed after), scored on theirs.
struct FoldEvaluation {
  Confusion train, test, decoded;  // train: the first train_demos per training participant
  int demos = 0, exact_argmax = 0, exact_decoded = 0;  // held-out demonstrations
  double train_seconds = 0;
  std::vector<size_t> held_out;                     // indices into the demos
  std::vector<Segmentation> by_argmax, by_decoder;  // per held-out demonstration
};
FoldEvaluation evaluate_fold(const Pipeline& pipeline, const PluginRegistry& registry,
                             const std::vector<LabelledDemo>& demos, const FoldData& data,
                             const std::string& model, const std::string& held_out, int train_demos,
                             const std::filesystem::path& model_file);

}  // namespace ilbert
