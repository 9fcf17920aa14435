// Recording an agent that unscene does not drive: the writer of run directories for loops run
// elsewhere (the Python module's unscene.Recorder, a C++ program of the user's). What it
// writes is an ordinary run directory (docs/formats.md), the same files `unscene run` writes,
// so it renders, views, compares and makes figures alike. `unscene run` records its episodes
// through the same EpisodeRecorder, and both publish an episode's steps while it is recorded
// (EpisodePublisher), for the viewer to follow.
#pragma once

#include <chrono>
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

// ---- Episodes being recorded ----
// While an episode is recorded, its steps so far are published in the run directory, so that
// the viewer can follow it up to its latest step (docs/formats.md, "Episodes being recorded"):
//   recording/<episode_id>/episode.json   the episode, its renderer and its writer (pid, host),
//                                         written once, atomically
//   recording/<episode_id>/steps.jsonl    the record's lines so far, appended whole; a reader
//                                         leaves out a torn last line
//   recording/<episode_id>/beliefs.part   (an agent with a mapper) beliefs.bin's per-step
//                                         chunks so far, without its header; torn tail left out
// The lines are the ones the saved record's steps.jsonl will hold. The directory is removed
// once the episode's record is saved; a run that stops first leaves it, which the viewer shows
// as interrupted and --resume removes.
inline constexpr const char* kRecordingDir = "recording";

class EpisodePublisher {
 public:
  // Publishes `episode` in run_dir/recording/<episode_id>/ from the first publish() on, at most
  // once every `interval_s` seconds (0: at every publish()). `renderer` draws its pictures.
  EpisodePublisher(const std::filesystem::path& run_dir, const Episode& episode,
                   std::string renderer, double interval_s);
  // Closes its files and leaves them: a run that fails keeps its episode's last steps.
  ~EpisodePublisher();
  EpisodePublisher(const EpisodePublisher&) = delete;
  EpisodePublisher& operator=(const EpisodePublisher&) = delete;

  // Appends the steps of `so_far` not published yet, unless the last publish was less than the
  // interval ago. Throws Error naming a file that cannot be written.
  void publish(const EpisodeRecord& so_far);
  // Saves the ended episode's record in `dir` as save_record() does, byte for byte, with the
  // belief maps compressed for the recording reused rather than compressed again (most of a
  // record's cost); then removes the recording.
  void save(EpisodeRecord record, const std::filesystem::path& dir,
            const std::string& metrics_line);
  // Removes the episode's recording: its record is saved, or will not be.
  void remove();
  const std::filesystem::path& dir() const { return dir_; }

 private:
  void append(int fd, const std::string& bytes, const char* file);

  std::filesystem::path dir_;
  std::string head_;  // episode.json, written at the first publish
  double interval_s_;
  int steps_fd_ = -1, beliefs_fd_ = -1;
  size_t published_ = 0;          // steps on disk
  size_t beliefs_published_ = 0;  // their maps on disk, once the agent has made any
  std::string belief_chunks_;     // those maps, as beliefs.bin holds them after its header
  bool has_beliefs_ = false;
  std::chrono::steady_clock::time_point last_;
};

// An episode being recorded, as its directory holds it so far.
struct Recording {
  EpisodeRecord record;   // the whole steps so far (and their maps, when read); no metrics
  bool has_maps = false;  // beliefs.part holds maps of the steps
  long writer_pid = 0;
  std::string writer_host;
};
// Reads a recording/<episode_id>/ directory through `read` (as load_record does): the head's
// format, version, renderer, writer and episode; every complete line of steps.jsonl, checked as
// a record's are (a torn last line is left out; there may be no step yet); and as many steps as
// beliefs.part has whole chunks, whose maps are decoded with `maps` (the costly part: a list of
// the steps needs none). Throws Error naming the file, the line and the problem.
Recording load_recording(const std::filesystem::path& dir, const RecordFileReader& read,
                         bool maps = true);
// Whether a recording's writer is known to be gone: it ran on this host and its process is
// not alive.
bool recording_writer_gone(const Recording& recording);
// Removes the recordings under `run` whose writer is gone (or which have no head, a writer
// killed before its first publish): before a resumed run records again.
void remove_dead_recordings(const std::filesystem::path& run);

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
  // The open episode is published for the viewer (EpisodePublisher) at most once every this
  // many seconds; 0 after every step.
  double publish_interval_s = 1;
};

// Writes a run directory episode by episode. Every file is written to a temporary name and
// renamed; run.json says "running" until close() and "failed" if the recorder is dropped
// without it. The open episode is published in recording/ as it goes (EpisodePublisher).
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
  // step, names [A-Za-z0-9_-]{1,32}, shown by the viewer), then publishes the steps so far
  // (at most once every publish_interval_s). Throws Error when no episode is open or the
  // Env's last action is not `action`.
  void log_step(Action action, const AgentDebug& debug,
                const std::vector<std::pair<std::string, double>>& scalars = {},
                const std::vector<std::pair<std::string, Image>>& images = {});
  // Writes the open episode's directory (its metrics.json last) and removes its recording;
  // returns its metrics.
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
  std::string record_renderer() const;  // the open episode's record's: gl where none drew

  RecorderOptions options_;
  std::filesystem::path work_;  // out, or a sibling while an old run is being replaced
  std::string run_json_head_;
  std::vector<Episode> episodes_;
  std::vector<std::string> lines_;
  const Env* env_ = nullptr;
  std::string renderer_;  // of the open episode
  std::optional<EpisodeRecorder> open_;
  std::optional<EpisodePublisher> published_;  // the open episode's, in recording/
  std::optional<RunSummary> summary_;
};

}  // namespace unscene
