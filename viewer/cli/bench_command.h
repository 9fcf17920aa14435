// `unscene bench`: Google Benchmark programs for each stage (docs/performance.md).
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_bench_command(CLI::App& app);

}  // namespace unscene
