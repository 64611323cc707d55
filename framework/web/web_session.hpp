// What the pages of `ilbert serve` act on: the pipeline's Session, the
// model folder (the same ModelStore and Refiner as `ilbert execute`), the
// demonstrations recorded from the page, and one run at a time on its own
// thread, paced to the pipeline's tick rate and refined by web_teacher
// through the process's DialogueChannel. Every method returns the JSON the
// API answers with, or throws HttpError (400 bad request, 409 conflict).
#pragma once

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "event_hub.hpp"
#include "ilbert/demo_source.hpp"
#include "ilbert/dialogue.hpp"
#include "ilbert/folder_lock.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/session.hpp"
#include "scene_view.hpp"
#include "words.hpp"

namespace ilbert::web {

using json = nlohmann::json;

struct RunRequest {
  std::string scenario;
  std::uint64_t seed = 1;
  double speed = 1.0;  // 1 = the pipeline's tick_hz in real time
};

class WebSession {
 public:
  /// Opens `model_dir` if it holds a model (replaying its history); `lock`
  /// is the folder's, held for the session's life.
  WebSession(Session& session, std::filesystem::path model_dir, EventHub& hub, FolderLock lock);
  ~WebSession();
  WebSession(const WebSession&) = delete;
  WebSession& operator=(const WebSession&) = delete;

  json state();  // everything a page shows on load
  json model();  // the model and its tree, or null

  json demos();
  json start_demo(const std::string& profile);
  json stop_demo();
  /// The live take between Start and Stop (a demo source that films): its
  /// frames so far, whether its source ended, its error; null if none.
  json take_status();
  /// Its latest frame as a JPEG (404 if there is no live take; empty before
  /// the first frame).
  std::string take_preview();
  json remove_demo(const std::string& id);
  /// Recordings on disk under the pipeline's folder (paths relative to it),
  /// and adding one of them to the demonstrations.
  json available_recordings();
  json add_recording(const std::string& relative);
  json learn();

  json run(const RunRequest& request);
  json pause(bool paused);
  json stop();
  json reset(const RunRequest& request);

  json history();
  json undo();

  /// The answer of a page to question `id`: 409 if it is not the waiting one
  /// (another page answered first), 400 if it does not fit the question.
  json answer(long id, const DialogueReply& reply);

  const std::filesystem::path& model_dir() const { return model_dir_; }

  /// The latest state as a labelled picture (GET /api/scene.png, the side
  /// view with ?view=side); 404 if the
  /// pipeline has no world to draw.
  SceneView::Picture scene_picture(SceneView::View view);

 private:
  struct RunStopped {};
  void require_idle(const char* what);
  void stop_run();
  void run_thread(RunRequest request);
  void on_tick(const TickReport& report, const std::vector<double>& values);
  void publish_model_if_changed();
  /// model_json_ from the store (mu_ held).
  void snapshot_model();
  /// Tells the pages the model (and so the history) changed.
  void publish_model(const json& snapshot);
  /// The scene of a tick; `frame` (if given) gets the poses it was made of.
  json scene_json(const Backend& backend, PoseFrame* frame = nullptr) const;
  /// The open question in words (mu_ held): the features outside their
  /// learned range, from the failed node or the action's post-condition.
  json question_words_locked(const PendingQuestion& pq) const;
  json demo_json(const std::filesystem::path& dir);
  json run_state_locked() const;
  json take_json_locked() const;
  static constexpr int kPreviewWidth = 480;  // pixels: a preview, not the recording
  std::filesystem::path demos_dir() const { return model_dir_ / "recordings"; }
  std::filesystem::path next_demo_dir() const;
  /// A demonstration between Start and Stop (marked kPendingMark).
  static bool pending(const std::filesystem::path& demo_dir);
  void drop_pending_demo();
  /// Learn: the new model into a staging folder, then the folders swapped
  /// (replace_folder).
  void replace_model(const LearnedModel& m);
  static constexpr const char* kPendingMark = ".recording";
  std::vector<std::string> recordings_on_disk() const;

  Session& session_;
  const std::filesystem::path model_dir_;
  EventHub& hub_;
  std::vector<std::string> entities_;
  Words words_;
  FolderLock lock_;
  std::unique_ptr<SceneView> scene_view_;  // null: the pipeline has no world
  PoseFrame step_frame_;                   // the poses of step_scene_ (run thread only)

  std::mutex mu_;  // everything below but the run's atomics
  std::optional<ModelStore> store_;
  std::map<std::string, json> demo_cache_;        // id -> its JSON (segmentation)
  std::optional<std::string> recording_profile_;  // Start pressed, Stop not yet
  std::filesystem::path pending_demo_;            // its folder (empty: none made)
  std::unique_ptr<LiveTake> take_;                // filming into it (a camera source)
  std::uint64_t pending_seed_ = 0;
  std::thread runner_;
  bool running_ = false;
  RunRequest current_;
  json last_run_;    // how the last run ended
  json tick_json_;   // the last tick
  json step_scene_;  // the scene of the tick being reported (run thread only)
  NodeId last_failed_node_ = -1;
  json model_json_;  // the snapshot pages read while a run owns the model
  long model_json_revision_ = -2;
  long question_words_id_ = -1;  // the question question_words_ is of
  json question_words_;
  std::string previous_answer_;  // in words, for the next question's context
  std::string wanted_action_;    // chosen, not learned yet: the demonstration starts with it

  std::atomic<bool> stop_{false};
  std::atomic<bool> paused_{false};
  std::condition_variable pause_cv_;
  std::mutex pause_mu_;
  std::chrono::steady_clock::time_point next_tick_;
  double period_s_ = 1.0 / 30.0;
};

}  // namespace ilbert::web
