#include "viewer/view_command.h"

#include <csignal>
#include <cstdio>

#include "viewer/web_server.h"

namespace unscene {
namespace {

WebServer* serving = nullptr;

void on_signal(int) {
  if (serving) serving->stop();
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto runs = std::make_shared<std::vector<std::string>>();
  auto port = std::make_shared<int>(8080);
  auto host = std::make_shared<std::string>("127.0.0.1");
  CLI::App* cmd = app.add_subcommand("view", "Serve the interactive web viewer for run directories");
  cmd->add_option("runs", *runs, "run directories")->required();
  cmd->add_option("--port", *port, "port (0 picks a free one)")->capture_default_str()->check(CLI::Range(0, 65535));
  cmd->add_option("--host", *host, "address to bind; the default keeps it to this machine")->capture_default_str();
  cmd->callback([=] {
    std::vector<std::filesystem::path> dirs(runs->begin(), runs->end());
    WebServer server(dirs);
    const int bound = server.bind(*host, *port);
    std::printf("unscene view: %zu run%s at http://%s:%d/  (Ctrl-C to stop)\n", dirs.size(), dirs.size() == 1 ? "" : "s",
                host->c_str(), bound);
    std::fflush(stdout);
    serving = &server;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    server.serve();
    serving = nullptr;
  });
}

}  // namespace unscene
