// Per-module logging through spdlog. Levels come from the UNSCENE_LOG environment variable:
// a default level and per-module overrides, e.g. `UNSCENE_LOG=warn,sim=debug,viewer=info`.
// Messages go to stderr, so they never mix with a command's output on stdout.
#pragma once

#include <spdlog/spdlog.h>

namespace unscene {

enum class Module { sim, render, agent, viewer };

// The logger of one module, created on first use with the level UNSCENE_LOG gives it.
spdlog::logger& log(Module module);

}  // namespace unscene
