#include "viewer/web_server.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <list>
#include <map>
#include <mutex>
#include <regex>

#include "render/map_image.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/io.h"
#include "viewer/composer.h"
#include "viewer/rasterizer.h"
#include "viewer/record.h"
#include "viewer/run_driver.h"
#include "viewer/web_assets.h"

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

const std::regex kEpisodeId("^[A-Za-z0-9_-]{1,64}$");

// Thrown by handlers, answered as {"error": message} with its status.
struct HttpError {
  int status;
  std::string message;
};

// A JSON file of a run; a corrupt one is an error naming it, not the parser's bare text.
json parse_file(const fs::path& path) {
  try {
    return json::parse(read_file(path));
  } catch (const json::exception& e) {
    const std::string what = e.what();
    throw Error(path.string() + ": not valid JSON: " + what.substr(what.find("] ") + 2));
  }
}

bool inside(const fs::path& root, const fs::path& path) {
  std::error_code ec;
  const fs::path r = fs::canonical(root, ec);
  if (ec) return false;
  const fs::path p = fs::canonical(path, ec);
  if (ec) return false;
  const auto [end, _] = std::mismatch(r.begin(), r.end(), p.begin(), p.end());
  return end == r.end();
}

// Episode ids sort as numbers when they are numbers, so "10" follows "9".
bool id_before(const std::string& a, const std::string& b) {
  const bool da = !a.empty() && std::all_of(a.begin(), a.end(), ::isdigit);
  const bool db = !b.empty() && std::all_of(b.begin(), b.end(), ::isdigit);
  if (da && db && a.size() != b.size()) return a.size() < b.size();
  return a < b;
}

std::string mime_of(const std::string& name) {
  if (name.size() > 5 && name.substr(name.size() - 5) == ".html") return "text/html; charset=utf-8";
  if (name.size() > 3 && name.substr(name.size() - 3) == ".js") return "text/javascript; charset=utf-8";
  if (name.size() > 4 && name.substr(name.size() - 4) == ".css") return "text/css; charset=utf-8";
  return "application/octet-stream";
}

struct Run {
  fs::path dir;
  std::string name;
  std::unique_ptr<HouseSet> houses;  // opened on first use
  std::mutex mutex;
};

// A composer for one episode at one scale, kept while it is being looked at.
struct Drawing {
  EpisodeRecord record;
  std::unique_ptr<Composer> composer;
  Rasterizer rasterizer;
  std::mutex mutex;
};

}  // namespace

struct WebServer::Impl {
  std::vector<std::unique_ptr<Run>> runs;
  httplib::Server server;
  std::mutex drawings_mutex;
  std::list<std::pair<std::string, std::shared_ptr<Drawing>>> drawings;  // most recent first
  static constexpr size_t kDrawings = 6;

  Run& run(const std::string& index) {
    const size_t i = std::stoul(index);
    if (i >= runs.size()) throw HttpError{404, "no run " + index};
    return *runs[i];
  }

  fs::path episode_dir(Run& r, const std::string& id) {
    if (!std::regex_match(id, kEpisodeId)) throw HttpError{400, "bad episode id"};
    const fs::path dir = r.dir / "episodes" / id;
    std::error_code ec;
    if (!fs::is_directory(dir, ec) || !fs::exists(dir / "episode.json", ec)) throw HttpError{404, "no episode " + id};
    if (!inside(r.dir, dir)) throw HttpError{403, "episode outside its run"};
    return dir;
  }

  // Every finished episode's metrics line: metrics.jsonl for a finished run, else the
  // per-episode completion marks, each written atomically, so a live run reads consistently.
  json episodes(Run& r) {
    json out = json::array();
    std::error_code ec;
    bool complete = false;
    try {
      complete = json::parse(read_file(r.dir / "run.json")).value("status", "") == "complete";
    } catch (const std::exception&) {
    }
    if (complete && fs::exists(r.dir / "metrics.jsonl", ec)) {
      const std::string text = read_file(r.dir / "metrics.jsonl");
      size_t start = 0;
      int number = 0;
      while (start < text.size()) {
        const size_t end = text.find('\n', start);
        const std::string line = text.substr(start, end - start);
        const std::string where = (r.dir / "metrics.jsonl").string() + ":" + std::to_string(++number);
        if (!line.empty()) {
          metrics_from_json_line(line, where);  // every field checked, errors name the line
          out.push_back(json::parse(line));
        }
        if (end == std::string::npos) break;
        start = end + 1;
      }
      return out;
    }
    std::vector<std::string> ids;
    if (fs::is_directory(r.dir / "episodes", ec))
      for (const auto& entry : fs::directory_iterator(r.dir / "episodes", ec)) {
        const std::string id = entry.path().filename().string();
        if (entry.is_symlink(ec) || !inside(r.dir, entry.path())) continue;  // nothing from outside the run
        if (std::regex_match(id, kEpisodeId) && fs::exists(entry.path() / "metrics.json", ec)) ids.push_back(id);
      }
    std::sort(ids.begin(), ids.end(), id_before);
    for (const std::string& id : ids) {
      try {
        out.push_back(json::parse(read_file(r.dir / "episodes" / id / "metrics.json")));
      } catch (const std::exception&) {
        // A mark being replaced at this instant; it will be there on the next reload.
      }
    }
    return out;
  }

  const House& house(Run& r, const std::string& scene) {
    std::lock_guard<std::mutex> lock(r.mutex);
    if (!r.houses) r.houses = std::make_unique<HouseSet>(run_houses_dir(r.dir));
    return r.houses->get(scene);
  }

  std::shared_ptr<Drawing> drawing(Run& r, size_t run_index, const std::string& id, int scale) {
    const std::string key = std::to_string(run_index) + "/" + id + "/" + std::to_string(scale);
    {
      std::lock_guard<std::mutex> lock(drawings_mutex);
      for (auto it = drawings.begin(); it != drawings.end(); ++it)
        if (it->first == key) {
          drawings.splice(drawings.begin(), drawings, it);
          return it->second;
        }
    }
    auto d = std::make_shared<Drawing>();
    d->record = load_record(episode_dir(r, id));
    d->composer = std::make_unique<Composer>(house(r, d->record.episode.scene_id), d->record, ComposerSettings{scale, 1});
    std::lock_guard<std::mutex> lock(drawings_mutex);
    drawings.emplace_front(key, d);
    if (drawings.size() > kDrawings) drawings.pop_back();
    return d;
  }

  json episode_detail(Run& r, const std::string& id) {
    const EpisodeRecord record = load_record(episode_dir(r, id));
    json steps = json::array();
    for (const StepRecord& s : record.steps) {
      json point_error = nullptr;
      if (s.predicted_point) {
        const Vec3 d = *s.predicted_point - record.episode.goal_position();
        point_error = std::hypot(d.x(), d.z());
      }
      steps.push_back({{"t", s.t},
                       {"position", {s.pose.position.x(), s.pose.position.y(), s.pose.position.z()}},
                       {"yaw_deg", s.pose.yaw * 180 / M_PI},
                       {"action", s.action ? json(std::string(name_of(*s.action))) : json(nullptr)},
                       {"collided", s.collided},
                       {"geodesic_distance", std::isfinite(s.geodesic_distance) ? json(s.geodesic_distance) : json(nullptr)},
                       {"point_error", point_error},
                       {"room_type", s.room_type ? json(std::string(name_of(*s.room_type))) : json(nullptr)},
                       {"map_iou", s.map_iou ? json(*s.map_iou) : json(nullptr)}});
    }
    std::error_code ec;
    const json metrics = json::parse(metrics_to_json_line(record.episode.episode_id, record.episode.scene_id,
                                                          record.episode.target, record.metrics));
    return {{"episode_id", record.episode.episode_id},
            {"scene_id", record.episode.scene_id},
            {"target_room_type", std::string(name_of(record.episode.target))},
            {"geodesic_distance", record.episode.geodesic_distance},
            {"metrics", metrics},
            {"frames", record.steps.size() + 1},
            {"has_video", fs::exists(r.dir / "episodes" / id / "video.mp4", ec)},
            {"has_beliefs", !record.beliefs.empty()},
            {"steps", steps}};
  }

  template <class F>
  httplib::Server::Handler guarded(F f) {
    return [f](const httplib::Request& request, httplib::Response& response) {
      auto fail = [&](int status, const std::string& message) {
        response.status = status;
        response.set_content(json{{"error", message}}.dump(), "application/json");
      };
      try {
        f(request, response);
      } catch (const HttpError& e) {
        fail(e.status, e.message);
      } catch (const Error& e) {
        fail(500, e.what());
      } catch (const std::exception& e) {
        fail(400, e.what());
      }
    };
  }

  void routes() {
    auto asset = [](const std::string& name, httplib::Response& response) {
      const auto& assets = web_assets();
      const auto it = assets.find(name);
      if (it == assets.end()) throw HttpError{404, "not found"};
      response.set_content(std::string(it->second), mime_of(name).c_str());
    };
    server.Get("/", guarded([asset](const httplib::Request&, httplib::Response& res) { asset("index.html", res); }));
    server.Get(R"(/(app\.js|style\.css))",
               guarded([asset](const httplib::Request& req, httplib::Response& res) { asset(req.matches[1], res); }));
    server.Get("/api/runs", guarded([this](const httplib::Request&, httplib::Response& res) {
      json out = json::array();
      for (size_t i = 0; i < runs.size(); ++i) {
        json summary = nullptr;
        std::error_code ec;
        if (fs::exists(runs[i]->dir / "summary.json", ec)) summary = parse_file(runs[i]->dir / "summary.json");
        const json info = parse_file(runs[i]->dir / "run.json");
        if (!info.is_object() || !info.contains("config") || !info["config"].is_object())
          throw Error((runs[i]->dir / "run.json").string() + ": missing field 'config'");
        out.push_back({{"index", i}, {"name", runs[i]->name}, {"status", info.value("status", "")},
                       {"agent", info.at("config").value("agent", "")}, {"summary", summary}});
      }
      res.set_content(out.dump(), "application/json");
    }));
    server.Get(R"(/api/runs/(\d+)/episodes)", guarded([this](const httplib::Request& req, httplib::Response& res) {
      json list = episodes(run(req.matches[1]));
      // Optional filters: ?success=0|1&target=...&outcome=...&scene=...
      json kept = json::array();
      for (const json& e : list) {
        if (req.has_param("success") && e["success"].get<bool>() != (req.get_param_value("success") == "1")) continue;
        if (req.has_param("target") && e["target_room_type"] != req.get_param_value("target")) continue;
        if (req.has_param("outcome") && e["outcome"] != req.get_param_value("outcome")) continue;
        if (req.has_param("scene") && e["scene_id"] != req.get_param_value("scene")) continue;
        kept.push_back(e);
      }
      res.set_content(kept.dump(), "application/json");
    }));
    server.Get(R"(/api/runs/(\d+)/episodes/([^/]+))", guarded([this](const httplib::Request& req, httplib::Response& res) {
      res.set_content(episode_detail(run(req.matches[1]), req.matches[2]).dump(), "application/json");
    }));
    server.Get(R"(/api/runs/(\d+)/episodes/([^/]+)/frames/(\d+)\.png)",
               guarded([this](const httplib::Request& req, httplib::Response& res) {
                 const size_t index = std::stoul(req.matches[1]);
                 Run& r = run(req.matches[1]);
                 const int scale = req.has_param("scale") ? std::stoi(req.get_param_value("scale")) : 1;
                 if (scale < 1 || scale > 4) throw HttpError{400, "scale must lie in [1, 4]"};
                 auto d = drawing(r, index, req.matches[2], scale);
                 const int frame = std::stoi(req.matches[3]);
                 std::lock_guard<std::mutex> lock(d->mutex);
                 if (frame < 0 || frame >= d->composer->frame_count()) throw HttpError{404, "no frame " + std::string(req.matches[3])};
                 res.set_content(encode_png(d->rasterizer.draw(d->composer->describe(frame))), "image/png");
               }));
    server.Get(R"(/api/runs/(\d+)/episodes/([^/]+)/video\.mp4)",
               guarded([this](const httplib::Request& req, httplib::Response& res) {
                 const fs::path path = episode_dir(run(req.matches[1]), req.matches[2]) / "video.mp4";
                 std::error_code ec;
                 if (!fs::exists(path, ec)) throw HttpError{404, "no video for this episode"};
                 if (!inside(run(req.matches[1]).dir, path)) throw HttpError{403, "video outside its run"};
                 res.set_content(read_file(path), "video/mp4");
                 res.set_header("Content-Disposition", "attachment; filename=\"video.mp4\"");
               }));
    server.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (!res.body.empty()) return;
      res.set_content(json{{"error", res.status == 404 ? "not found" : "bad request"}}.dump(), "application/json");
    });
  }
};

WebServer::WebServer(std::vector<fs::path> runs) : impl_(new Impl) {
  if (runs.empty()) throw UsageError("give at least one run directory");
  for (const fs::path& dir : runs) {
    std::error_code ec;
    if (!fs::exists(dir / "run.json", ec)) throw Error(dir.string() + ": not a run directory (no run.json)");
    auto r = std::make_unique<Run>();
    r->dir = fs::canonical(dir);
    r->name = r->dir.filename().string();
    impl_->runs.push_back(std::move(r));
  }
  impl_->routes();
}

WebServer::~WebServer() { stop(); }

int WebServer::bind(const std::string& host, int port) {
  const int bound = port == 0 ? impl_->server.bind_to_any_port(host.c_str())
                              : (impl_->server.bind_to_port(host.c_str(), port) ? port : -1);
  if (bound < 0) throw Error("cannot listen on " + host + ":" + std::to_string(port));
  return bound;
}

void WebServer::serve() { impl_->server.listen_after_bind(); }

void WebServer::stop() {
  if (impl_->server.is_running()) impl_->server.stop();
}

}  // namespace unscene
