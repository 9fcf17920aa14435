// `unscene view`: serve the web viewer for one or more run directories.
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_view_command(CLI::App& app);

}  // namespace unscene
