// The project's aims for the study (issues 13 and 25), of 20 participants
// like the paper's cohort. The paper's own figures are no C++ data: they are
// the task pipeline's `study.paper` block (StudyReference).
#pragma once

namespace ilbert::study_aims {

inline constexpr int kParticipants = 20;  // the base of the aims below

inline constexpr int kBtTrue = 19, kBtClassifier = 18;   // of 20
inline constexpr int kFirstRunOwnTree = 19;              // of 20 (issue 25)
inline constexpr int kReactivity = 18, kExtension = 18;  // of 20 trials (issue 25)
/// Per participant, every kind (asked, followed, propagated, retries).
inline constexpr double kSecondRunChanges = 0.5;

}  // namespace ilbert::study_aims
