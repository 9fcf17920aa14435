#include "viewer/cli/view_command.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>

#include "viewer/web/web_server.h"

namespace unscene {
namespace {

std::atomic<WebServer*> serving{nullptr};
volatile std::sig_atomic_t signals = 0;

// The first Ctrl-C or SIGTERM stops the server (async-signal-safe: an atomic store and a
// write); a second one exits at once, whatever a worker is doing.
void on_signal(int) {
  if (signals++ > 0) ::_exit(130);
  if (WebServer* server = serving.load()) server->stop();
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto runs = std::make_shared<std::vector<std::string>>();
  auto port = std::make_shared<int>(8080);
  auto host = std::make_shared<std::string>("127.0.0.1");
  CLI::App* cmd =
      app.add_subcommand("view", "Serve the interactive web viewer for run directories");
  cmd->add_option("runs", *runs, "run directories")->required();
  cmd->add_option("--port", *port, "port (0 picks a free one)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--host", *host,
                  "address or name to bind; requests must name it (or a loopback address) in "
                  "their Host header. The default keeps the viewer to this machine")
      ->capture_default_str();
  cmd->callback([=] {
    std::vector<std::filesystem::path> dirs(runs->begin(), runs->end());
    WebServer server(dirs);
    const int bound = server.bind(*host, *port);
    const bool v6 = host->find(':') != std::string::npos;
    std::printf("unscene view: %zu run%s at http://%s%s%s:%d/  (Ctrl-C to stop)\n", dirs.size(),
                dirs.size() == 1 ? "" : "s", v6 ? "[" : "", host->c_str(), v6 ? "]" : "", bound);
    std::fflush(stdout);
    serving.store(&server);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    server.serve();
    serving.store(nullptr);
  });
}

}  // namespace unscene
