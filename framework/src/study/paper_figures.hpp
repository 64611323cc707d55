// The seed paper's figures (Mayr et al., ILBERT), copied as data for the
// side-by-side columns of `eval study`'s results.md. Section in each comment.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace ilbert::paper {

inline constexpr int kMainParticipants = 20;  // §4.3

// §4.3.2, Figure 7A, of 20 participants.
inline constexpr int kSegmentationExact = 10;  // correct action sequence in all three demos
inline constexpr int kBtClassifierLabels = 10;
inline constexpr int kBtTrueLabels = 14;      // manual labels
inline constexpr int kTaskDoneWithUser = 20;  // both runs (a fallback tree where needed)

// §4.3.3, Table 4: changes per participant over the 9-10 learned trees.
inline constexpr double kFirstRunPre = 4.67, kFirstRunPost = 1.89;
inline constexpr double kSecondRunPre = 1.78, kSecondRunPost = 0.11;

// Table 4 totals per action: {first run, second run} (its rows: Move-to-Trash,
// Grasp-Trash, Move-to-Trashcan, Release-Trash, the goal).
inline const std::map<std::string, std::pair<int, int>> kTable4Pre = {{"move_to_trash", {8, 6}},
                                                                      {"grasp_trash", {7, 3}},
                                                                      {"move_to_trashcan", {14, 2}},
                                                                      {"release_trash", {12, 0}},
                                                                      {"goal", {5, 5}}};
inline const std::map<std::string, std::pair<int, int>> kTable4Post = {{"move_to_trash", {5, 0}},
                                                                       {"grasp_trash", {7, 0}},
                                                                       {"move_to_trashcan", {2, 1}},
                                                                       {"release_trash", {5, 0}},
                                                                       {"goal", {0, 0}}};

// Tables 1 (pre-study, 22 folds) and 2 (extended): per model {acc train,
// acc test, f1 train, f1 test, precision, recall}, keyed by opencv_ml_window's
// classifier names.
inline const std::map<std::string, std::vector<double>> kTable1 = {
    {"logistic_regression", {0.824, 0.800, 0.802, 0.795, 0.771, 0.871}},
    {"perceptron", {0.777, 0.754, 0.775, 0.752, 0.735, 0.869}},
    {"linear_svm", {0.839, 0.812, 0.811, 0.803, 0.779, 0.877}},
    {"svm_poly3", {0.913, 0.849, 0.894, 0.856, 0.843, 0.897}},
    {"knn", {0.985, 0.751, 0.971, 0.841, 0.833, 0.864}},
    {"decision_tree", {1.0, 0.666, 1.0, 0.801, 0.802, 0.821}},
    {"random_forest", {1.0, 0.725, 1.0, 0.853, 0.856, 0.867}},
    {"mlp", {0.951, 0.797, 0.937, 0.853, 0.845, 0.883}}};
/// What the paper's Table 2 cohort added to Table 1's data (§4.3.1).
inline constexpr const char* kTable2Cohort =
    "42 demonstrations (20 of the task as Table 1 shows it, 22 from a start state Table 1 "
    "never shows)";
inline const std::map<std::string, std::vector<double>> kTable2 = {
    {"logistic_regression", {0.837, 0.813, 0.820, 0.808, 0.785, 0.882}},
    {"perceptron", {0.781, 0.752, 0.792, 0.772, 0.752, 0.870}},
    {"linear_svm", {0.849, 0.824, 0.828, 0.818, 0.796, 0.885}},
    {"svm_poly3", {0.916, 0.853, 0.900, 0.863, 0.850, 0.901}},
    {"knn", {0.982, 0.766, 0.967, 0.843, 0.835, 0.867}},
    {"decision_tree", {1.0, 0.683, 1.0, 0.807, 0.808, 0.821}},
    {"random_forest", {1.0, 0.759, 1.0, 0.860, 0.861, 0.875}},
    {"mlp", {0.952, 0.813, 0.941, 0.863, 0.856, 0.887}}};

// The project's aims (issue 13), beside the paper's.
inline constexpr int kAimBtTrue = 19, kAimBtClassifier = 18;   // of 20
inline constexpr int kAimFirstRunOwnTree = 19;                 // of 20 (issue 25)
inline constexpr int kAimReactivity = 18, kAimExtension = 18;  // of 20 trials (issue 25)
/// Per participant, every kind (asked, followed, propagated, retries).
inline constexpr double kAimSecondRunChanges = 0.5;

}  // namespace ilbert::paper
