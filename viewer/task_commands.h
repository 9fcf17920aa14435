// `unscene episodes` (RoomNav episode files) and `unscene run` (an agent preset over
// episodes, with records, metrics and summaries).
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_episodes_command(CLI::App& app);
void add_run_command(CLI::App& app, const std::string& command_line);

}  // namespace unscene
