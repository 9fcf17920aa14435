#include "viewer/cli/view_command.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>

#include "sim/error.h"
#include "viewer/cli/cli_options.h"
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
  auto live = std::make_shared<bool>(false);
  auto live_options = std::make_shared<LiveOptions>();
  live_options->out = "live";
  CLI::App* cmd = app.add_subcommand(
      "view", "Serve the interactive web viewer for run directories; --live steps agents from it");
  cmd->add_option("runs", *runs, "run directories (optional with --live)");
  cmd->add_flag("--live", *live,
                "also serve live episodes: pick an episode of --episodes in the browser and step "
                "an agent, drive with the keyboard, swap a component; each session is recorded "
                "as a run directory in --out");
  cmd->add_option("--houses", live_options->houses, "--live: directory of *.house.json plans");
  cmd->add_option("--episodes", live_options->episodes, "--live: the episodes file to pick from");
  cmd->add_option("--agent", live_options->agents,
                  "--live: a preset offered (repeat for several, the first is the default; "
                  "default mapgen+pointpred+pointnav)")
      ->expected(1)  // one preset an --agent, so that run directories after it stay runs
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--nav", live_options->nav, "--live: the point navigator sessions start with")
      ->capture_default_str()
      ->check(CLI::IsMember({"planner", "oracle"}));
  cmd->add_option("--models", live_options->models_dir,
                  "--live: directory of model files (default: the shipped assets/models)");
  cmd->add_option("--out", live_options->out,
                  "--live: where each session's run directory (live-N) is written")
      ->capture_default_str();
  cmd->add_option("--max-sessions", live_options->max_sessions,
                  "--live: live sessions open at once")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--idle-timeout", live_options->idle_timeout_s,
                  "--live: seconds after which an untouched session is closed (its run completed)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 86400.0));
  cmd->add_option("--port", *port, "port (0 picks a free one)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--host", *host,
                  "address or name to bind; requests must name it (or a loopback address) in "
                  "their Host header. The default keeps the viewer to this machine")
      ->capture_default_str();
  cmd->callback([=] {
    std::vector<std::filesystem::path> dirs(runs->begin(), runs->end());
    std::optional<LiveOptions> with_live;
    if (*live) {
      if (live_options->houses.empty() || live_options->episodes.empty())
        throw UsageError("--live needs --houses and --episodes");
      with_live = *live_options;
    } else {
      for (const char* option : {"--houses", "--episodes", "--agent", "--out", "--max-sessions",
                                 "--idle-timeout", "--models", "--nav"})
        if (cmd->count(option)) throw UsageError(std::string(option) + " needs --live");
      if (dirs.empty()) throw UsageError("give at least one run directory (or --live)");
    }
    WebServer server(dirs, {}, with_live);
    const int bound = server.bind(*host, *port);
    const bool v6 = host->find(':') != std::string::npos;
    std::printf("unscene view: %zu run%s%s at http://%s%s%s:%d/  (%sCtrl-C to stop)\n", dirs.size(),
                dirs.size() == 1 ? "" : "s", *live ? " and live episodes" : "", v6 ? "[" : "",
                host->c_str(), v6 ? "]" : "", bound,
                *live ? "live episodes on the page #/live; " : "");
    std::fflush(stdout);
    serving.store(&server);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    server.serve();
    serving.store(nullptr);
  });
}

}  // namespace unscene
