// The opencv_ml_window segmenter without its plugin shell: training (window,
// z-scoring, class balancing, classifier, sequence model), per-frame scores,
// decoding into segments, and the model file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "ilbert/segmenter.hpp"
#include "opencv_ml_window/classifiers.hpp"
#include "opencv_ml_window/decoder.hpp"
#include "opencv_ml_window/window.hpp"

namespace ilbert::segmentation {

/// Model file format version (`ilbert_segmenter:` in the file).
inline constexpr int kSegmenterModelVersion = 1;

enum class Decoder { Argmax, Viterbi };

struct SegmenterConfig {
  ModelParams model;
  WindowSpec window;
  int samples_per_class = 1000;        // balanced training set: this many frames of every class
  std::string idle_class = "nothing";  // frames outside every labelled segment
  Decoder decoder = Decoder::Viterbi;
  int min_segment_frames = 0;  // 0: half the shortest training segment
  double transition_smoothing = 0.01;
  double score_floor = 1e-4;
};

/// What training reports.
struct TrainingSummary {
  int frames = 0;           // labelled frames available
  int balanced_frames = 0;  // frames the classifier was fit on
  std::vector<int> class_frames;
  double seconds = 0;
};

class WindowSegmenter {
 public:
  explicit WindowSegmenter(SegmenterConfig config = {});

  const SegmenterConfig& config() const { return config_; }
  /// The decoder is a run-time choice; the model holds both.
  void set_decoder(Decoder d) { config_.decoder = d; }
  bool trained() const { return classifier_.trained(); }
  const std::vector<std::string>& classes() const { return classes_; }
  const std::vector<std::string>& features() const { return features_; }
  const SequenceModel& sequence_model() const { return sequence_; }

  /// `actions`: the pipeline's actions (the classes, with the idle class
  /// appended; an action no example shows is kept but never predicted).
  /// Throws InputError if the examples' features differ from each other, a
  /// label is not an action, or fewer than two classes are shown.
  TrainingSummary train(const std::vector<LabelledSeries>& examples,
                        const std::vector<std::string>& actions);

  /// frames x classes: the classifier's scores per frame.
  Eigen::MatrixXf scores(const FeatureSeries& features) const;
  /// Per-frame class indices by the configured decoder.
  std::vector<int> decode(const Eigen::MatrixXf& scores) const;
  /// Class runs without the idle class, as segments.
  Segmentation to_segments(const std::vector<int>& labels) const;
  /// scores -> decode -> to_segments. Throws InputError (naming `source`)
  /// if `features` are not the ones trained on.
  Segmentation segment(const FeatureSeries& features, const std::string& source) const;

  /// The model file's text (OpenCV YAML, matrices in base64).
  std::string serialize(const std::string& task) const;
  /// Throws InputError naming `file`: not a segmenter model, another format
  /// version or task, corrupt content.
  void deserialize(const std::string& text, const std::string& file, const std::string& task);
  /// Atomic write; read + deserialize + the features check.
  void save(const std::filesystem::path& file, const std::string& task) const;
  void load(const std::filesystem::path& file, const std::string& task,
            const std::vector<std::string>& expected_features);

 private:
  cv::Mat window_samples(const FeatureSeries& features) const;

  SegmenterConfig config_;
  std::vector<std::string> classes_;
  std::vector<std::string> features_;
  int idle_ = -1;
  Standardizer standardizer_;
  FrameClassifier classifier_;
  SequenceModel sequence_;
};

}  // namespace ilbert::segmentation
