// The `unscene` command line: one executable, one subcommand per job (docs/cli.md).
#pragma once

namespace unscene {

// Parses and runs; returns the process exit status (0, 1 for errors, 2 for usage).
int run_cli(int argc, char** argv);

}  // namespace unscene
