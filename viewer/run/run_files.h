// The run directory's own files, parsed and checked (docs/formats.md, "Run directory"):
// run.json, metrics.jsonl and summary.json. Every reader of a run goes through these, so a
// corrupt file is one Error naming the file (and line) and the problem, never a raw parser
// message; the fuzzers (tests/fuzz) drive them with mutated files.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sim/metrics.h"
#include "sim/room_types.h"

namespace unscene {

// run.json: its status, the config fields other commands read, and the configuration
// binding (absent in runs of an older unscene).
struct RunFile {
  std::string status;  // running, complete or failed
  std::optional<std::string> agent;
  std::optional<std::string> nav;
  std::optional<std::string> houses;
  std::optional<std::string> episodes;
  std::optional<std::vector<std::pair<std::string, std::string>>> binding;
  // The episodes this run (this shard, or every rank's) is to record: the viewer's "N of M".
  std::optional<int> episodes_total;
};
RunFile parse_run_file(const std::string& text, const std::string& source);

// One line of metrics.jsonl (or an episode's metrics.json).
struct MetricsLine {
  std::string episode_id;
  std::string scene_id;
  RoomType target = RoomType::bathroom;
  EpisodeMetrics metrics;
};
std::vector<MetricsLine> parse_metrics_lines(const std::string& text, const std::string& source);

// summary.json: the figures over all episodes (per type and per outcome are checked too).
struct SummaryFile {
  std::string agent;
  std::string nav;
  int episodes = 0;
  double success = 0;
  double spl = 0;
};
SummaryFile parse_summary_file(const std::string& text, const std::string& source);

}  // namespace unscene
