// `unscene houses`: generate procedural house plans, or print statistics of a directory.
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_houses_command(CLI::App& app);

}  // namespace unscene
