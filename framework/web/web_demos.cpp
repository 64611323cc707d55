#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <optional>
#include <set>

#include "http_error.hpp"
#include "ilbert/error.hpp"
#include "ilbert/files.hpp"
#include "ilbert/folder_lock.hpp"
#include "ilbert/recording.hpp"
#include "web_session.hpp"

// The Demonstrate page: demonstrations made or picked from the page, and
// learning the model from them (swapped into the model folder whole).

namespace ilbert::web {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Demonstrations

json WebSession::demo_json(const fs::path& dir) {
  const std::string id = dir.filename().string();
  auto it = demo_cache_.find(id);
  if (it != demo_cache_.end()) return it->second;
  json j{{"id", id}};
  std::ifstream meta(dir / "source.json");
  if (meta) j["source"] = json::parse(meta, nullptr, false);
  // The run's thread may be segmenting extra demonstrations with the same
  // stages: this one is segmented once the run is over.
  if (running_) return j;
  const auto recs = find_recordings(dir);
  const Demonstration d = session_.prepare(Recording::load(recs.front()));
  j["frames"] = d.features.frames();
  j["fps"] = d.features.fps;
  json segs = json::array();
  for (const auto& s : d.segments)
    segs.push_back({{"action", s.action}, {"first", s.first}, {"last", s.last}});
  j["segments"] = segs;
  demo_cache_[id] = j;
  return j;
}

json WebSession::demos() {
  std::lock_guard lock(mu_);
  json list = json::array();
  std::error_code ec;
  if (!fs::is_directory(demos_dir(), ec)) return list;
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(demos_dir(), ec))
    if (e.is_directory() && !pending(e.path())) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  for (const auto& d : dirs) {
    try {
      list.push_back(demo_json(d));
    } catch (const InputError& e) {
      list.push_back({{"id", d.filename().string()}, {"error", e.what()}});
    }
  }
  return list;
}

json WebSession::start_demo(const std::string& profile) {
  std::lock_guard lock(mu_);
  require_idle("demonstrate");
  if (!session_.pipeline().stage("demos"))
    throw HttpError(400, "the pipeline has no demo source (stages.demos)");
  drop_pending_demo();
  // The demonstration is asked of the demo source now, so a request it
  // refuses (an unknown profile, a camera that is not there) is refused at
  // Start; Stop adds it. Until then its folder is marked and left out of
  // the list and of learning.
  const fs::path dir = next_demo_dir();
  DemoRequest req;
  req.out_dir = dir;
  req.participants = 1;
  req.demos_per_participant = 1;
  // The folder's number seeds the synthetic participant.
  req.seed = std::stoull(dir.filename().string().substr(5));
  req.profile = profile;
  write_file_atomic(dir / kPendingMark, profile + "\n");
  std::vector<fs::path> made;
  try {
    // A source that films records from now until Stop; the others make
    // their demonstration at once.
    take_ = session_.demo_source().start_take(req);
    if (!take_) made = session_.make_demos(req);
  } catch (const InputError& e) {
    take_.reset();
    std::error_code ec;
    fs::remove_all(dir, ec);
    throw HttpError(400, e.what());
  }
  // A source of recordings already on disk yields those, not a new one:
  // Stop says so.
  const std::string inside = (dir / "").string();
  if (!take_ && (made.empty() || made.front().string().compare(0, inside.size(), inside) != 0)) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  } else {
    pending_demo_ = dir;
    pending_seed_ = req.seed;
  }
  recording_profile_ = profile;
  hub_.publish("demos", "{}");
  return run_state_locked();
}

json WebSession::stop_demo() {
  json made;
  std::unique_ptr<LiveTake> take;
  fs::path dir;
  std::string profile;
  std::uint64_t seed = 0;
  {
    std::lock_guard lock(mu_);
    require_idle("demonstrate");
    if (!recording_profile_)
      throw HttpError(409, "no demonstration is being recorded (press Start)");
    profile = *recording_profile_;
    recording_profile_.reset();
    if (pending_demo_.empty())
      throw HttpError(409,
                      "the pipeline's demo source does not record new demonstrations: pick a "
                      "recording from the pipeline's folder");
    dir = pending_demo_;
    seed = pending_seed_;
    pending_demo_.clear();
    take = std::move(take_);
  }
  json source{{"profile", profile}, {"seed", seed}};
  if (take) {
    // Outside the lock: a camera that hangs holds this request (a few
    // seconds at most), never the pages' reads.
    try {
      take->finish();
    } catch (const InputError& e) {
      take.reset();
      std::error_code ec;
      fs::remove_all(dir, ec);
      throw HttpError(400, e.what());
    }
    const LiveTake::Status st = take->status();
    source = {{"camera", true}, {"frames", st.frames}, {"seconds", st.seconds}};
  }
  {
    std::lock_guard lock(mu_);
    write_file_atomic(dir / "source.json", source.dump() + "\n");
    std::error_code ec;
    fs::remove(dir / kPendingMark, ec);
    try {
      made = demo_json(dir);
    } catch (const InputError& e) {
      // Kept and listed with its error (as any demonstration that cannot be
      // read) once the page reads the list again.
      throw HttpError(400, e.what());
    }
  }
  hub_.publish("demos", "{}");
  return made;
}

json WebSession::take_status() {
  std::lock_guard lock(mu_);
  return take_json_locked();
}

json WebSession::take_json_locked() const {
  if (!take_) return nullptr;
  const LiveTake::Status st = take_->status();
  json j{{"frames", st.frames}, {"seconds", st.seconds}, {"ended", st.ended}};
  if (!st.error.empty()) j["error"] = st.error;
  return j;
}

std::string WebSession::take_preview() {
  std::lock_guard lock(mu_);
  if (!take_) throw HttpError(404, "no demonstration is being recorded from a camera");
  return take_->preview_jpeg(kPreviewWidth);
}

void WebSession::drop_pending_demo() {
  take_.reset();  // stops the camera before its folder goes
  std::error_code ec;
  if (!pending_demo_.empty()) fs::remove_all(pending_demo_, ec);
  pending_demo_.clear();
}

bool WebSession::pending(const fs::path& demo_dir) {
  std::error_code ec;
  return fs::exists(demo_dir / kPendingMark, ec);
}

fs::path WebSession::next_demo_dir() const {
  int n = 1;
  std::error_code ec;
  while (fs::exists(demos_dir() / ("demo_" + std::to_string(n)), ec)) ++n;
  return demos_dir() / ("demo_" + std::to_string(n));
}

std::vector<std::string> WebSession::recordings_on_disk() const {
  // A bounded walk: a pipeline folder is small, but it is the user's.
  constexpr int kMaxDepth = 4;
  constexpr std::size_t kMax = 500;
  std::vector<std::string> out;
  const fs::path root = session_.pipeline().dir;
  std::error_code ec;
  const fs::path model = fs::weakly_canonical(model_dir_, ec);
  fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec), end;
  for (; !ec && it != end && out.size() < kMax; it.increment(ec)) {
    if (!it->is_directory(ec)) continue;
    const std::string name = it->path().filename().string();
    if (it.depth() >= kMaxDepth || name.empty() || name[0] == '.' ||
        fs::weakly_canonical(it->path(), ec) == model) {
      it.disable_recursion_pending();
      continue;
    }
    if (fs::exists(it->path() / "meta.yaml", ec)) {
      out.push_back(fs::relative(it->path(), root, ec).generic_string());
      it.disable_recursion_pending();
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

json WebSession::available_recordings() {
  std::lock_guard lock(mu_);
  return recordings_on_disk();
}

json WebSession::add_recording(const std::string& relative) {
  json made;
  {
    std::lock_guard lock(mu_);
    require_idle("add");
    const auto known = recordings_on_disk();
    // Only a recording the listing offered: never a path the request made up.
    if (std::find(known.begin(), known.end(), relative) == known.end())
      throw HttpError(404, "no recording '" + relative + "' in the pipeline's folder");
    const fs::path source = fs::canonical(session_.pipeline().dir / relative);
    const fs::path dir = next_demo_dir();
    fs::create_directories(dir);
    fs::create_directory_symlink(source, dir / source.filename());
    write_file_atomic(dir / "source.json", json{{"recording", relative}}.dump() + "\n");
    try {
      made = demo_json(dir);
    } catch (const InputError& e) {
      std::error_code ec;
      fs::remove_all(dir, ec);
      throw HttpError(400, e.what());
    }
  }
  hub_.publish("demos", "{}");
  return made;
}

json WebSession::remove_demo(const std::string& id) {
  {
    std::lock_guard lock(mu_);
    require_idle("remove");
    const fs::path dir = demos_dir() / id;
    std::error_code ec;
    if (id.empty() || id.find('/') != std::string::npos || id == "." || id == ".." ||
        !fs::is_directory(dir, ec))
      throw HttpError(404, "no demonstration '" + id + "'");
    fs::remove_all(dir, ec);
    demo_cache_.erase(id);
  }
  hub_.publish("demos", "{}");
  return {{"removed", id}};
}

json WebSession::learn() {
  json snapshot;
  {
    std::lock_guard lock(mu_);
    require_idle("learn");
    std::vector<fs::path> recordings;
    std::error_code ec;
    if (fs::is_directory(demos_dir(), ec))
      for (const auto& e : fs::directory_iterator(demos_dir(), ec))
        if (e.is_directory() && !pending(e.path()))
          for (const auto& r : find_recordings(e.path())) recordings.push_back(r);
    if (recordings.empty()) throw HttpError(409, "learn: record a demonstration first");
    std::sort(recordings.begin(), recordings.end());
    LearnedModel m;
    try {
      m = session_.learn(session_.prepare_all(recordings));
    } catch (const InputError& e) {
      throw HttpError(400, e.what());
    } catch (const TaskError& e) {
      throw HttpError(409, e.what());
    }
    replace_model(m);
    store_.emplace(ModelStore::open(model_dir_, session_.pipeline()));
    snapshot_model();
    snapshot = model_json_;
  }
  publish_model(snapshot);
  return snapshot;
}

void WebSession::replace_model(const LearnedModel& m) {
  // The new model is written whole into a sibling folder, with everything
  // of the folder that is not the old model (the demonstrations) linked in,
  // and the two folders are swapped in one rename: a kill at any point
  // leaves the old model with its history, or the new one without. A
  // failure before the swap keeps the old model in use.
  replace_folder(model_dir_, lock_, [&](const fs::path& staging) {
    save_model(m, staging);
    static const std::set<std::string> kOldModel = {
        "conditions.yaml", "motions.yaml",       "bt.xml", "bt.dot",     "bt.svg",
        "history.jsonl",   "history.jsonl.torn", ".lock",  "extra_demos"};
    for (const auto& e : fs::directory_iterator(model_dir_)) {
      const std::string name = e.path().filename().string();
      if (kOldModel.count(name) || name.find(".tmp-") != std::string::npos) continue;
      fs::copy(e.path(), staging / name,
               fs::copy_options::recursive | fs::copy_options::create_hard_links |
                   fs::copy_options::copy_symlinks);
    }
  });
  store_.reset();
  demo_cache_.clear();
}

}  // namespace ilbert::web
