#include "web_server.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "event_hub.hpp"
#include "front_door.hpp"
#include "http_error.hpp"
#include "ilbert/error.hpp"
#include "ilbert/folder_lock.hpp"
#include "json_body.hpp"
#include "request_guard.hpp"
#include "task_pool.hpp"
#include "web_session.hpp"

namespace ilbert::web {

namespace fs = std::filesystem;

namespace {

std::mutex g_stop_mu;
std::function<void()> g_stop;  // of the server that is listening

const char* mime_type(const fs::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".js") return "text/javascript; charset=utf-8";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".png") return "image/png";
  if (e == ".json") return "application/json";
  if (e == ".ico") return "image/x-icon";
  return "application/octet-stream";
}

void send_json(httplib::Response& res, const nlohmann::json& j, int status = 200) {
  res.status = status;
  res.set_content(j.dump(), "application/json");
}

/// Wraps a handler: HttpError and InputError become JSON errors.
template <class F>
httplib::Server::Handler api(F fn) {
  return [fn](const httplib::Request& req, httplib::Response& res) {
    try {
      send_json(res, fn(req));
    } catch (const HttpError& e) {
      send_json(res, {{"error", e.what()}}, e.status());
    } catch (const EnvironmentError& e) {  // disk full, permission denied: the machine's
      send_json(res, {{"error", e.what()}}, 500);
    } catch (const InputError& e) {
      send_json(res, {{"error", e.what()}}, 400);
    } catch (const TaskError& e) {
      send_json(res, {{"error", e.what()}}, 409);
    }
  };
}

struct BodyLimits {
  std::size_t max_bytes;
  int max_seconds;
};

/// A route that changes something: its JSON body read as it arrives, never
/// beyond `max_bytes` (a chunked body too) nor `max_seconds`, then `fn(body)`.
template <class F>
httplib::Server::HandlerWithContentReader api_post(BodyLimits limits, F fn) {
  auto handler = api(fn);
  return [handler, limits](const httplib::Request& req, httplib::Response& res,
                           const httplib::ContentReader& read) {
    std::string body;
    bool too_big = false, too_slow = false;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(limits.max_seconds);
    const bool whole = read([&](const char* data, std::size_t n) {
      if (body.size() + n > limits.max_bytes) {
        too_big = true;
        return false;
      }
      // Checked as each piece arrives: a client that sends nothing at all is
      // dropped by the read timeout.
      if (std::chrono::steady_clock::now() > deadline) {
        too_slow = true;
        return false;
      }
      body.append(data, n);
      return true;
    });
    if (too_big || too_slow || !whole) {
      res.set_header("Connection", "close");
      if (too_big)
        send_json(
            res,
            {{"error", "the request body is over " + std::to_string(limits.max_bytes) + " bytes"}},
            413);
      else if (too_slow)
        send_json(res,
                  {{"error", "the request body did not arrive within " +
                                 std::to_string(limits.max_seconds) + " s"}},
                  408);
      else
        send_json(res, {{"error", "the request body could not be read"}}, 400);
      return;
    }
    httplib::Request with_body = req;
    with_body.body = std::move(body);
    handler(with_body, res);
  };
}

RunRequest run_request(const JsonBody& b) {
  RunRequest r;
  r.scenario = b.text("scenario").value_or("");
  r.seed = static_cast<std::uint64_t>(b.integer("seed", 0, 1000000000).value_or(1));
  r.speed = b.number("speed", 0.01, 1000).value_or(1.0);
  return r;
}

/// The file under `root` that `url_path` names, or nothing: no "..", no
/// hidden or absolute segments, nothing that resolves (through links) outside
/// `root`, regular files only.
std::optional<fs::path> asset_file(const fs::path& root, const std::string& url_path) {
  if (url_path.empty() || url_path[0] != '/') return std::nullopt;
  if (url_path.find('\0') != std::string::npos || url_path.find('\\') != std::string::npos)
    return std::nullopt;
  std::string rel = url_path.substr(1);
  if (rel.empty()) rel = "index.html";
  std::stringstream parts(rel);
  for (std::string seg; std::getline(parts, seg, '/');)
    if (seg.empty() || seg[0] == '.') return std::nullopt;
  std::error_code ec;
  const fs::path file = fs::weakly_canonical(root / rel, ec);
  if (ec) return std::nullopt;
  const std::string r = root.string() + "/";
  if (file.string().compare(0, r.size(), r) != 0) return std::nullopt;
  if (!fs::is_regular_file(file, ec)) return std::nullopt;
  return file;
}

std::string read_asset(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream data;
  data << in.rdbuf();
  return data.str();
}

/// The files index.html names by their content (`app.js?v=TAG`).
constexpr const char* kTaggedAssets[] = {"app.js", "app.css"};

/// A short name of a file's bytes (not a secret: it only tells versions apart).
std::string content_tag(const fs::path& file) {
  char tag[17];
  std::snprintf(tag, sizeof tag, "%016zx", std::hash<std::string>{}(read_asset(file)));
  return tag;
}

}  // namespace

fs::path default_asset_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return exe.parent_path().parent_path() / "share" / "ilbert" / "web";
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host == "[::1]" || host.rfind("127.", 0) == 0;
}

void stop_serving() {
  std::lock_guard lock(g_stop_mu);
  if (g_stop) g_stop();
}

void serve(Session& session, ServeOptions o) {
  if (o.assets.empty()) o.assets = default_asset_dir();
  std::error_code ec;
  if (!fs::is_regular_file(o.assets / "index.html", ec))
    throw InputError(SourceLocation{o.assets.string()},
                     "serve: no web pages here (index.html missing); give --assets DIR");
  const fs::path assets = fs::canonical(o.assets);
  fs::create_directories(o.model_dir, ec);
  if (ec)
    throw InputError(SourceLocation{o.model_dir.string()},
                     "serve: cannot create the model folder: " + ec.message());
  // One writer: `execute`, `learn` or another `serve` on this folder is
  // refused (exit 3) while the pages may change it.
  FolderLock lock(o.model_dir, false, "stop that one first");
  if (o.token.empty()) o.token = make_token();

  EventHub hub;
  WebSession web(session, o.model_dir, hub, std::move(lock));
  httplib::Server svr;
  const std::size_t max_threads = std::max(o.max_threads, o.max_streams + 16);
  svr.new_task_queue = [max_threads] { return new TaskPool(max_threads); };
  svr.set_payload_max_length(o.max_body);
  // SO_REUSEADDR only: the library's default SO_REUSEPORT would let a second
  // server share the port and take half of the pages' requests.
  svr.set_socket_options([no_delay = o.no_delay](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, reinterpret_cast<void*>(&yes), sizeof(yes));
    // Accepted sockets inherit it: no answer waits for a delayed ACK.
    if (no_delay)
      setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, reinterpret_cast<void*>(&yes), sizeof(yes));
  });
  svr.set_read_timeout(o.read_timeout_s, 0);
  svr.set_write_timeout(10, 0);
  // One request per connection behind the front door: it opens a new one
  // for every request, so a connection answered before its body was read (a
  // refusal, a body over the limit) is closed, never read on as the next
  // request, and no idle connection holds one of the library's threads. The
  // client's connection may carry more (the front door's keep-alive).
  svr.set_keep_alive_max_count(1);

  GuardConfig guard;
  guard.token = o.token;
  guard.token_for_reads = !is_loopback(o.host);
  guard.bound_host = o.host;
  guard.max_body = o.max_body;
  svr.set_pre_routing_handler([&guard](const httplib::Request& req, httplib::Response& res) {
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("X-Frame-Options", "DENY");
    res.set_header("Referrer-Policy", "no-referrer");
    // Only the page's own files: no inline script, nothing from elsewhere.
    res.set_header("Content-Security-Policy",
                   "default-src 'self'; img-src 'self' data:; style-src 'self'; "
                   "script-src 'self'; connect-src 'self'; frame-ancestors 'none'");
    bool set_cookie = false;
    if (auto refused = check_request(guard, req, set_cookie)) {
      // Refused before the body is read; the connection is not reused.
      res.set_header("Connection", "close");
      send_json(res, {{"error", refused->error}}, refused->status);
      return httplib::Server::HandlerResponse::Handled;
    }
    // The token once in the address bar; the cookie carries it for the
    // page's own reads and event stream (EventSource cannot set headers).
    if (set_cookie)
      res.set_header("Set-Cookie",
                     "ilbert_token=" + guard.token + "; Path=/; HttpOnly; SameSite=Strict");
    return httplib::Server::HandlerResponse::Unhandled;
  });

  const BodyLimits body_limits{o.max_body, o.request_timeout_s};
  svr.Get("/api/state", api([&](const httplib::Request&) { return web.state(); }));
  svr.Get("/api/model", api([&](const httplib::Request&) { return web.model(); }));
  svr.Get("/api/demos", api([&](const httplib::Request&) { return web.demos(); }));
  svr.Get("/api/recordings",
          api([&](const httplib::Request&) { return web.available_recordings(); }));
  svr.Get("/api/history", api([&](const httplib::Request&) { return web.history(); }));
  svr.Get("/api/demos/take", api([&](const httplib::Request&) { return web.take_status(); }));
  // The live take's latest frame, polled by the Demonstrate page (204
  // before the first frame).
  svr.Get("/api/demos/preview", [&](const httplib::Request&, httplib::Response& res) {
    try {
      const std::string jpeg = web.take_preview();
      res.set_header("Cache-Control", "no-store");
      if (jpeg.empty())
        res.status = 204;
      else
        res.set_content(jpeg, "image/jpeg");
    } catch (const HttpError& e) {
      send_json(res, {{"error", e.what()}}, e.status());
    }
  });
  svr.Post("/api/demos/add", api_post(body_limits, [&](const httplib::Request& req) {
             JsonBody b(req.body, {"recording"});
             b.require("recording");
             return web.add_recording(*b.text("recording", 1000));
           }));
  svr.Post("/api/demos/start", api_post(body_limits, [&](const httplib::Request& req) {
             JsonBody b(req.body, {"profile"});
             return web.start_demo(b.text("profile").value_or(""));
           }));
  svr.Post("/api/demos/stop", api_post(body_limits, [&](const httplib::Request& req) {
             JsonBody b(req.body, {});
             return web.stop_demo();
           }));
  svr.Post("/api/demos/remove", api_post(body_limits, [&](const httplib::Request& req) {
             JsonBody b(req.body, {"id"});
             b.require("id");
             return web.remove_demo(*b.text("id"));
           }));
  svr.Post("/api/learn", api_post(body_limits, [&](const httplib::Request& req) {
             JsonBody b(req.body, {});
             return web.learn();
           }));
  svr.Post("/api/run", api_post(body_limits, [&](const httplib::Request& req) {
             return web.run(run_request(JsonBody(req.body, {"scenario", "seed", "speed"})));
           }));
  svr.Post("/api/reset", api_post(body_limits, [&](const httplib::Request& req) {
             return web.reset(run_request(JsonBody(req.body, {"scenario", "seed", "speed"})));
           }));
  svr.Post("/api/pause", api_post(body_limits, [&](const httplib::Request& req) {
             JsonBody b(req.body, {"paused"});
             b.require("paused");
             return web.pause(*b.boolean("paused"));
           }));
  svr.Post("/api/stop", api_post(body_limits, [&](const httplib::Request& req) {
             JsonBody b(req.body, {});
             return web.stop();
           }));
  svr.Post("/api/undo", api_post(body_limits, [&](const httplib::Request& req) {
             JsonBody b(req.body, {});
             return web.undo();
           }));
  svr.Post("/api/answer", api_post(body_limits, [&](const httplib::Request& req) {
             JsonBody b(req.body, {"id", "yes", "action", "show", "keep", "profile"});
             b.require("id");
             DialogueReply r;
             r.yes = b.boolean("yes").value_or(false);
             r.action = b.text("action").value_or("");
             r.show = b.texts("show").value_or(std::vector<std::string>{});
             r.keep = b.texts("keep").value_or(std::vector<std::string>{});
             r.profile = b.text("profile").value_or("");
             return web.answer(*b.integer("id", 1, 1L << 50), r);
           }));
  // Anything else that carries a body is refused without reading it.
  const auto no_route = [](const httplib::Request&, httplib::Response& res,
                           const httplib::ContentReader&) {
    res.set_header("Connection", "close");
    send_json(res, {{"error", "no such API"}}, 404);
  };
  svr.Post("/.*", no_route);
  svr.Put("/.*", no_route);
  svr.Patch("/.*", no_route);
  svr.Delete("/.*", no_route);
  // Each open stream holds a thread: at most max_streams of them.
  std::atomic<std::size_t> streams{0};
  const std::size_t max_streams = o.max_streams;
  svr.Get("/api/events", [&](const httplib::Request&, httplib::Response& res) {
    if (streams.fetch_add(1) >= max_streams) {
      streams.fetch_sub(1);
      res.set_header("Retry-After", "5");
      send_json(res,
                {{"error", "too many open event streams (" + std::to_string(max_streams) +
                               "); close a page"}},
                503);
      return;
    }
    res.set_header("Cache-Control", "no-store");
    auto cursor = std::make_shared<EventHub::Cursor>();
    res.set_chunked_content_provider(
        "text/event-stream",
        [&hub, cursor](std::size_t, httplib::DataSink& sink) {
          const std::string chunk = hub.next(*cursor, std::chrono::milliseconds(1000));
          if (chunk.empty() || !sink.is_writable()) return false;
          return sink.write(chunk.data(), chunk.size());
        },
        [&streams](bool) { streams.fetch_sub(1); });
  });
  // The scene as a picture (scene_view.hpp), rendered on this thread, once
  // per state; `?view=side` the side view; `?tick=` only makes each address new.
  svr.Get("/api/scene.png", [&](const httplib::Request& req, httplib::Response& res) {
    try {
      const std::string view = req.get_param_value("view");
      if (!view.empty() && view != "side" && view != "overview")
        throw HttpError(400,
                        "scene: view is 'overview' or 'side', not '" + view.substr(0, 40) + "'");
      const SceneView::Picture picture =
          web.scene_picture(view == "side" ? SceneView::View::Side : SceneView::View::Overview);
      res.set_header("Cache-Control", "no-store");
      res.set_header("X-Ilbert-Tick", std::to_string(picture.tick));
      res.set_content(picture.png, "image/png");
    } catch (const HttpError& e) {
      send_json(res, {{"error", e.what()}}, e.status());
    }
  });
  svr.Get("/api/.*", [](const httplib::Request&, httplib::Response& res) {
    send_json(res, {{"error", "no such API"}}, 404);
  });
  const std::string token = o.token;
  svr.Get("/.*", [assets, token](const httplib::Request& req, httplib::Response& res) {
    const auto file = asset_file(assets, req.path);
    if (!file) {
      res.status = 404;
      res.set_content("not found\n", "text/plain");
      return;
    }
    std::string body = read_asset(*file);
    // The page's proof that it is the page: the token, read by its script
    // (a page of another site cannot read this answer).
    const std::string slot = "<meta name=\"ilbert-token\" content=\"\">";
    const auto at = file->filename() == "index.html" ? body.find(slot) : std::string::npos;
    if (at != std::string::npos) {
      body.replace(at, slot.size(), "<meta name=\"ilbert-token\" content=\"" + token + "\">");
      // The page names its script and style by their content: a browser
      // keeps them and a reload fetches neither (the page is drawn one
      // round trip sooner), and a changed file has another name.
      for (const char* name : kTaggedAssets) {
        const std::string plain = std::string("\"") + name + "\"";
        const auto ref = body.find(plain);
        if (ref != std::string::npos)
          body.replace(ref, plain.size(),
                       std::string("\"") + name + "?v=" + content_tag(assets / name) + "\"");
      }
      res.set_header("Cache-Control", "no-store");
    } else if (req.has_param("v") && req.get_param_value("v") == content_tag(*file)) {
      res.set_header("Cache-Control", "public, max-age=31536000, immutable");
    } else {
      res.set_header("Cache-Control", "no-cache");
    }
    res.set_content(body, mime_type(*file));
  });
  svr.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
          if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
        }
        spdlog::error("serve: {}", what);  // the details in the log, not to the client
        send_json(res, {{"error", "internal error"}}, 500);
      });

  // The address the pages use is the front door's (front_door.hpp): it
  // reads each request's head within bounds, then relays the connection to
  // the library on a loopback port of its own.
  int port = 0;
  const int public_fd = listen_on(o.host, o.port, port);
  const int inner_port = svr.bind_to_any_port("127.0.0.1");
  if (inner_port < 0) {
    ::close(public_fd);
    throw EnvironmentError("serve: cannot listen on a loopback port behind " + o.host + ":" +
                           std::to_string(port));
  }
  FrontDoorOptions door_options;
  door_options.read_timeout_s = o.read_timeout_s;
  door_options.head_timeout_s = o.request_timeout_s;
  door_options.max_connections = max_threads;
  door_options.no_delay = o.no_delay;
  door_options.keep_alive = o.keep_alive;
  FrontDoor door(public_fd, inner_port, door_options);
  std::thread door_thread([&door] { door.run(); });
  struct DoorCloser {  // however serve() ends
    FrontDoor& door;
    std::thread& thread;
    ~DoorCloser() {
      door.stop();
      if (thread.joinable()) thread.join();
    }
  } door_closer{door, door_thread};
  guard.port = port;
  const std::string host =
      o.host.find(':') != std::string::npos && o.host.front() != '[' ? "[" + o.host + "]" : o.host;
  std::string url = "http://" + host + ":" + std::to_string(port) + "/";
  if (guard.token_for_reads) url += "?token=" + o.token;
  // A stop may come before the server runs (the library ignores stop()
  // until then): asked for until listening has ended.
  std::mutex stop_mu;
  std::condition_variable stop_cv;
  bool stop_asked = false, listen_done = false;
  std::thread stopper([&] {
    std::unique_lock lock(stop_mu);
    stop_cv.wait(lock, [&] { return stop_asked || listen_done; });
    while (!listen_done) {
      lock.unlock();
      door.stop();     // no new connections; the relayed ones end
      hub.shutdown();  // the event streams end first: the server waits for its threads
      svr.stop();
      lock.lock();
      stop_cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return listen_done; });
    }
  });
  {
    std::lock_guard lock(g_stop_mu);
    g_stop = [&] {
      std::lock_guard l(stop_mu);
      stop_asked = true;
      stop_cv.notify_all();
    };
  }
  if (o.on_listening) o.on_listening(url, o.token);
  svr.listen_after_bind();
  {
    std::lock_guard lock(g_stop_mu);
    g_stop = nullptr;
  }
  {
    std::lock_guard lock(stop_mu);
    listen_done = true;
    stop_cv.notify_all();
  }
  stopper.join();
  hub.shutdown();
  web.stop();
}

}  // namespace ilbert::web
