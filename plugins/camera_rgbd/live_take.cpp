#include "live_take.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

namespace ilbert::camera {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

/// How long finish() waits for a camera whose read does not return: a Stop
/// never hangs the page on a frozen driver.
constexpr auto kStopWait = std::chrono::seconds(3);

/// What the capture thread and the take share. Held by both, so a thread
/// left behind by a frozen camera never outlives what it writes to.
struct Shared {
  CameraConfig config;
  fs::path dir;
  std::unique_ptr<CameraStream> stream;
  std::mutex mu;
  std::condition_variable cv;
  bool stop = false, done = false, ended = false;
  int frames = 0;
  std::string error;
  cv::Mat latest;  // colour, for the preview
};

void capture(const std::shared_ptr<Shared>& s) {
  cv::Mat c, d;
  const auto start = Clock::now();
  const auto period = std::chrono::duration<double>(1.0 / s->config.fps);
  // A file or image sequence is played as a camera would send it: one
  // frame per period, not as fast as the disk reads.
  const bool pace = !s->config.device();
  std::string error;
  bool ended = false;
  int frames = 0;
  try {
    for (;;) {
      {
        std::lock_guard lock(s->mu);
        if (s->stop) break;
      }
      if (s->config.max_frames > 0 && frames >= s->config.max_frames) {
        ended = true;
        break;
      }
      if (!s->stream->read(c, d)) {
        if (s->config.device())
          error = "camera_rgbd: the camera '" + s->config.color_name +
                  "' stopped sending frames after " + std::to_string(frames) + " (unplugged?)";
        ended = true;
        break;
      }
      if (!write_frame(s->dir, frames, c, d)) {
        error = "camera_rgbd: cannot write frame " + std::to_string(frames) + " into " +
                s->dir.string() + " (disk full?)";
        break;
      }
      ++frames;
      {
        std::lock_guard lock(s->mu);
        s->frames = frames;
        c.copyTo(s->latest);
      }
      if (pace) {
        std::unique_lock lock(s->mu);
        s->cv.wait_until(lock, start + std::chrono::duration_cast<Clock::duration>(period * frames),
                         [&] { return s->stop; });
      }
    }
  } catch (const InputError& e) {
    error = e.what();
  } catch (const std::exception& e) {  // OpenCV's own: a driver failing
    error = std::string("camera_rgbd: the camera failed: ") + e.what();
  }
  std::lock_guard lock(s->mu);
  if (!error.empty()) {
    // One line for the page.
    std::replace(error.begin(), error.end(), '\n', ' ');
    s->error = error;
  }
  s->ended = ended || !error.empty();
  s->done = true;
  s->cv.notify_all();
}

class CameraLiveTake final : public LiveTake {
 public:
  CameraLiveTake(const CameraConfig& config, const fs::path& dir) : s_(std::make_shared<Shared>()) {
    s_->config = config;
    s_->dir = dir;
    s_->stream = std::make_unique<CameraStream>(s_->config);
    fs::create_directories(dir);
    thread_ = std::thread([s = s_] { capture(s); });
  }
  ~CameraLiveTake() override { stop_thread(); }

  Status status() const override {
    std::lock_guard lock(s_->mu);
    Status st;
    st.frames = s_->frames;
    st.seconds = s_->frames / s_->config.fps;
    st.ended = s_->ended;
    st.error = s_->error;
    return st;
  }

  std::string preview_jpeg(int max_width) const override {
    cv::Mat frame;
    {
      std::lock_guard lock(s_->mu);
      if (s_->latest.empty()) return {};
      frame = s_->latest.clone();
    }
    if (max_width > 0 && frame.cols > max_width) {
      cv::Mat small;
      const double f = static_cast<double>(max_width) / frame.cols;
      cv::resize(frame, small, cv::Size(), f, f, cv::INTER_AREA);
      frame = small;
    }
    std::vector<unsigned char> jpeg;
    cv::imencode(".jpg", frame, jpeg, {cv::IMWRITE_JPEG_QUALITY, 75});
    return std::string(jpeg.begin(), jpeg.end());
  }

  fs::path finish() override {
    if (!stop_thread())
      throw InputError(s_->config.where, "camera_rgbd: the camera '" + s_->config.color_name +
                                             "' did not answer within 3 s; the take is lost");
    int frames;
    std::string error;
    {
      std::lock_guard lock(s_->mu);
      frames = s_->frames;
      error = s_->error;
    }
    if (!error.empty()) throw InputError(error);
    finish_recording(s_->config, s_->dir, 1, frames);
    spdlog::info("camera_rgbd: live take of {} frames into {}", frames, s_->dir.string());
    return s_->dir;
  }

 private:
  /// Asks the thread to stop and waits for it (kStopWait at most); false
  /// if it did not stop (left to end by itself: it holds what it uses).
  bool stop_thread() {
    if (!thread_.joinable()) return stopped_;
    std::unique_lock lock(s_->mu);
    s_->stop = true;
    s_->cv.notify_all();
    stopped_ = s_->cv.wait_for(lock, kStopWait, [&] { return s_->done; });
    lock.unlock();
    if (stopped_)
      thread_.join();
    else
      thread_.detach();
    return stopped_;
  }

  std::shared_ptr<Shared> s_;
  std::thread thread_;
  bool stopped_ = false;
};

}  // namespace

std::unique_ptr<LiveTake> start_live_take(const CameraConfig& config, const fs::path& dir) {
  return std::make_unique<CameraLiveTake>(config, dir);
}

}  // namespace ilbert::camera
