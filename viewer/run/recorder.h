// Recording an agent that unscene does not drive: the writer of run directories for loops run
// elsewhere (the Python module's unscene.Recorder, a C++ program of the user's). What it
// writes is an ordinary run directory (docs/formats.md), the same files `unscene run` writes,
// so it renders, views, compares and makes figures alike. `unscene run` records its episodes
// through the same EpisodeRecorder.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agent/agent.h"
#include "render/map_image.h"
#include "sim/env.h"
#include "sim/house.h"
#include "viewer/run/record.h"
#include "viewer/run/run_driver.h"

namespace unscene {

// One episode's record, built step by step from an Env and what the agent believed.
class EpisodeRecorder {
 public:
  // `env` has been reset to the episode; both must outlive the recorder.
  EpisodeRecorder(const House& house, const Env& env);

  // Records the steps the Env has taken since the last call (the first call also records
  // the start, t = 0), each with `debug`: what the agent believed when it chose the action.
  // `scalars` go with the newest step only.
  void record(const AgentDebug& debug,
              const std::vector<std::pair<std::string, double>>& scalars = {});
  // The record with the Env's metrics, the mean point error and the maps' confusion; an
  // agent error turns the outcome into agent_error. Records the start if nothing was.
  EpisodeRecord finish(const std::optional<std::string>& agent_error = std::nullopt);
  // The steps recorded so far, without the metrics (the live viewer composes its frames from
  // it as it grows, without a copy).
  const EpisodeRecord& so_far() const { return record_; }

 private:
  const House& house_;
  const Env& env_;
  EpisodeRecord record_;
  bool has_beliefs_ = false;
  double point_error_sum_ = 0;
  int point_errors_ = 0;
  std::array<int64_t, 9> confusion_{};
};

struct RecorderOptions {
  std::filesystem::path out;
  // The directory of the house plans the episodes are in: render and view read it.
  std::filesystem::path houses;
  std::string agent = "external";  // the name the run is shown under
  std::string nav;                 // the point navigator, where the agent has one
  std::string episodes;            // the episodes file, where there is one
  std::string renderer = "none";   // what filled the observations' images
  int resolution = 0;
  std::string command;      // how the run was made, for run.json
  std::string config_json;  // the user's own configuration, a JSON object, kept in run.json
  // Replace a run already at `out`; the old one stays until close() has written the new.
  bool overwrite = false;
};

// Writes a run directory episode by episode. Every file is written to a temporary name and
// renamed; run.json says "running" until close() and "failed" if the recorder is dropped
// without it.
class RunRecorder {
 public:
  // Throws Error naming the directory when `out` holds anything and overwrite is off, or
  // the options are not usable (no houses directory, config_json not an object).
  explicit RunRecorder(RecorderOptions options);
  ~RunRecorder();
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  // Begins an episode on a freshly reset Env of a house in the houses directory, whose
  // images `renderer` drew (the options' renderer when empty); throws Error while another
  // is open, or for an episode id already recorded.
  void start_episode(const House& house, const Env& env, const std::string& renderer = {});
  // After each env.step(action): records the step with the agent's debug state, its own
  // scalars, and its own image panels (episodes/<id>/images/<name>/NNNN.png, at most 4 a
  // step, names [A-Za-z0-9_-]{1,32}, shown by the viewer). Throws Error when no episode is
  // open or the Env's last action is not `action`.
  void log_step(Action action, const AgentDebug& debug,
                const std::vector<std::pair<std::string, double>>& scalars = {},
                const std::vector<std::pair<std::string, Image>>& images = {});
  // Writes the open episode's directory (its metrics.json last); returns its metrics.
  EpisodeMetrics end_episode(const std::optional<std::string>& agent_error = std::nullopt);
  // metrics.jsonl, summary.json and summary.md over the episodes recorded, run.json
  // "complete"; an open episode is ended first. Later calls return the same summary.
  RunSummary close();

  const std::filesystem::path& out() const { return options_.out; }
  int episodes() const { return static_cast<int>(episodes_.size()); }
  // The open episode's recorder (its record so far), or null between episodes; it lives
  // until end_episode() or close().
  const EpisodeRecorder* open_episode() const { return open_ ? &*open_ : nullptr; }

 private:
  void write_run_json(const std::string& status, const std::string& error = {});

  RecorderOptions options_;
  std::filesystem::path work_;  // out, or a sibling while an old run is being replaced
  std::string run_json_head_;
  std::vector<Episode> episodes_;
  std::vector<std::string> lines_;
  const Env* env_ = nullptr;
  std::string renderer_;  // of the open episode
  std::optional<EpisodeRecorder> open_;
  std::optional<RunSummary> summary_;
};

}  // namespace unscene
