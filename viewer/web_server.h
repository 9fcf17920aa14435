// `unscene view`: the interactive web viewer. A cpp-httplib server with a JSON API over one
// or more run directories and the single-page app of viewer/web/ (compiled in). It serves
// nothing but the app and files inside the given runs: ids are checked against a strict
// pattern and resolved paths must stay inside their run (no "..", no absolute paths, no
// symlinks out). Frames are composed on demand from the records, exactly as the video's.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace unscene {

class WebServer {
 public:
  // Throws Error when a directory is not a run (no run.json).
  explicit WebServer(std::vector<std::filesystem::path> runs);
  ~WebServer();

  // Binds (port 0 picks a free one) and returns the port; throws Error on failure.
  int bind(const std::string& host, int port);
  // Serves until stop(); call after bind().
  void serve();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace unscene
