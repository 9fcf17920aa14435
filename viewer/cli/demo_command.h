// `unscene demo`: the embedded default job that `make demo` runs.
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_demo_command(CLI::App& app);

}  // namespace unscene
