// `unscene view`: the interactive web viewer. A small HTTP/1.1 server with a JSON API over one
// or more run directories and the single-page app of viewer/web/app/ (compiled in). It serves
// nothing but the app and files inside the given runs: requests are parsed and routed by
// viewer/web/http_request.h (strict ids, no dot segments), every file it reads or sends must
// resolve inside its run (symlinks out are refused), and the Host header must name this
// server (DNS rebinding). Frames are composed on demand from the records, exactly as the
// video's.
//
// Threads: one thread accepts connections and reads and writes every socket without
// blocking; workers only compose answers to complete requests, so slow or half-sent clients
// never hold a worker. Frames (tens of milliseconds of CPU each) have workers of their own,
// so that JSON and files never wait behind them; encoded frames are cached (64 MiB). A request head
// must arrive within head_timeout_s of its first byte (idle_timeout_s between kept-alive requests),
// an answer be taken within write_timeout_s, or the connection is closed.
//
// With live options (`view --live`) it also serves /api/live/ (viewer/web/live_session.h):
// sessions stepping an agent from the browser, each recorded as a run directory that the
// server adds to its runs as it is made.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "viewer/web/live_session.h"

namespace unscene {

struct WebServerLimits {
  int workers = 4;              // threads answering JSON, files and the app
  int frame_workers = 0;        // threads composing frames; 0: one a core, 2 to 8
  int composers = 16;           // episodes (at one scale) whose composer is kept, most recent first
  int max_connections = 512;    // open at once; further ones are answered 503 and closed
  double head_timeout_s = 10;   // from a request's first byte to its blank line
  double idle_timeout_s = 10;   // a kept-alive connection without a new request
  double write_timeout_s = 30;  // an answer the client does not read
};

class WebServer {
 public:
  // Throws Error when a directory is not a run (no run.json), or the live options are not
  // usable. Without live options at least one run is needed.
  explicit WebServer(std::vector<std::filesystem::path> runs, WebServerLimits limits = {},
                     std::optional<LiveOptions> live = std::nullopt);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  // Binds `host` (a name or address; port 0 picks a free one) and returns the port. Host
  // headers naming a loopback address or `host` are served, others refused (403). Throws
  // Error, one line, when the address cannot be bound: one in use by another server (another
  // `unscene view`) is refused, never shared.
  int bind(const std::string& host, int port);
  // Serves until stop(); call after bind(), once.
  void serve();
  // Ends serve(): requests being composed finish, no new ones start. Safe to call from a
  // signal handler and from any thread, any number of times.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace unscene
