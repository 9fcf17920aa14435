#include "viewer/cli/cli.h"

#include <CLI/CLI.hpp>

#include <iostream>

#include "sim/error.h"
#include "viewer/cli/bench_command.h"
#include "viewer/cli/demo_command.h"
#include "viewer/cli/eval_command.h"
#include "viewer/cli/figure_command.h"
#include "viewer/cli/houses_command.h"
#include "viewer/run/mpi_world.h"
#include "viewer/cli/snapshot_command.h"
#include "viewer/cli/task_commands.h"
#include "viewer/cli/train_command.h"
#include "viewer/cli/view_command.h"

namespace unscene {

int run_cli(int argc, char** argv) {
  CLI::App app{
      "unscene: Room Navigation with amodal semantic maps, and a headless visual debugger"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "unscene 0.1.0");
  std::string command_line = "unscene";
  for (int i = 1; i < argc; ++i) command_line += std::string(" ") + argv[i];
  add_houses_command(app);
  add_episodes_command(app);
  add_run_command(app, command_line);
  add_train_command(app, command_line);
  add_eval_command(app, command_line);
  add_figure_command(app);
  add_snapshot_command(app);
  add_render_command(app);
  add_merge_command(app);
  add_view_command(app);
  add_demo_command(app);
  add_bench_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "unscene: usage: " << e.what() << "\n";
    std::cerr << "Run 'unscene --help' or 'unscene <command> --help' for usage.\n";
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "unscene: usage: " << e.what() << "\n";
    std::cerr << "Run 'unscene <command> --help' for usage.\n";
    return 2;
  } catch (const FailedOnAnotherRank&) {
    return 1;  // the rank that failed said why
  } catch (const Error& e) {
    std::cerr << "unscene: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    // Library errors (LibTorch's carry a backtrace) are cut to their first line.
    const std::string what = e.what();
    std::cerr << "unscene: error: " << what.substr(0, what.find('\n')) << "\n";
    return 1;
  }
  return 0;
}

}  // namespace unscene
