// `unscene episodes` (RoomNav episode files), `unscene run` (an agent preset over episodes,
// with records, metrics, summaries and videos) and `unscene render` (an episode's video or
// frames drawn again from its record), and `unscene merge` (the shards of one run joined).
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_episodes_command(CLI::App& app);
void add_run_command(CLI::App& app, const std::string& command_line);
void add_render_command(CLI::App& app);
void add_merge_command(CLI::App& app);

}  // namespace unscene
