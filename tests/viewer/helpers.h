// What the viewer tests share: commands run as a shell would, and the golden house with
// episodes in a scratch directory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "viewer/web/web_server.h"

namespace unscene::testing {

struct CommandOutcome {
  int status;          // the exit status; -1 when a signal ended it
  std::string output;  // stdout and stderr together
};

// Runs `command` with /bin/sh and collects what it prints.
CommandOutcome run_shell(const std::string& command);

// `unscene ARGS` (the build's binary), stderr joined to stdout.
CommandOutcome run_unscene(const std::string& args);

// Copies the golden house plan into DIR/houses and writes `count` of its episodes (drawn
// with `seed`) to DIR/episodes.json.gz; returns DIR/houses.
std::filesystem::path golden_house_with_episodes(const std::filesystem::path& dir, int count,
                                                 uint64_t seed);

// A WebServer for `runs` on an ephemeral loopback port, serving on its own thread until it
// is destroyed.
class ServingThread {
 public:
  explicit ServingThread(std::vector<std::filesystem::path> runs);
  ~ServingThread();
  int port() const { return port_; }

 private:
  WebServer server_;
  int port_;
  std::thread thread_;
};

}  // namespace unscene::testing
