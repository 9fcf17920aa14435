// `unscene snapshot`: one pose's RGB, depth, top-down map and ego crops as PNGs.
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_snapshot_command(CLI::App& app);

}  // namespace unscene
