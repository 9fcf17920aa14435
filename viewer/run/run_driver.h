// The run driver behind `unscene run`: runs an agent preset over episodes, in parallel,
// and writes the run directory (docs/formats.md):
//   run.json        command, configuration, versions, seeds, timings
//   metrics.jsonl   one line per episode, in file order; no wall-clock figures
//   summary.json    SPL and success overall and per target type, failure categories
//   summary.md      the same as a Markdown table
//   episodes/<id>/steps.jsonl, episodes/<id>/metrics.json
//   recording/<id>/ the steps so far of each episode being run (EpisodePublisher, recorder.h)
// Every file is written to a temporary name and renamed. An episode's metrics.json is its
// completion mark, which --resume trusts; the outputs do not depend on the thread count.
// A run directory is bound to one configuration (RunBinding, stored in run.json): a run of
// another configuration is refused rather than mixed into it, and a directory is only ever
// replaced once its replacement is complete under a temporary name.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "agent/presets.h"
#include "sim/metrics.h"
#include "viewer/run/record.h"
#include "viewer/video/render_episode.h"

namespace unscene {

// The run directory's layout (run.json's `format` and `version`, docs/formats.md); a run of
// another version is another configuration.
inline constexpr const char* kRunFormat = "unscene.run";
inline constexpr int kRunVersion = 1;

struct RunConfig {
  std::filesystem::path houses;
  std::filesystem::path episodes;
  std::filesystem::path out;
  AgentOptions agent;
  // What fills the observations' images: none, gl or embree; auto picks gl for agents that
  // see images and none for the others.
  std::string renderer = "auto";
  int resolution = 256;
  int max_episodes = -1;  // all
  int threads = 1;
  // One of N independent shards (--shard I/N, for schedulers without MPI): 1/N of the
  // episodes, grouped by house (share_out), merged with the other shards by merge_runs.
  int shard_index = 0, shard_count = 1;
  uint64_t seed = 0;
  bool resume = false;
  // Replace a run of another configuration (only once the new run is complete).
  bool force = false;
  bool progress = true;
  bool video = false;  // episodes/<id>/video.mp4, drawn from the record
  VideoOptions video_options;
  std::string command;  // as typed, for run.json
  // Each running episode is published in recording/<id>/ (for the viewer) at most once every
  // this many seconds; 0 after every step.
  double publish_interval_s = 1;
};

struct TypeSummary {
  int episodes = 0;
  double success = 0;
  double spl = 0;
};

struct RunSummary {
  int episodes = 0;
  double success = 0;
  double spl = 0;
  double path_length = 0;
  double geodesic_distance = 0;
  std::vector<TypeSummary> per_type;  // indexed by target type
  std::vector<int> outcomes;          // indexed by Outcome
};

// Under an MPI launcher the ranks share out the episodes (MpiWorld, docs/scale.md): every rank
// writes its own episodes into the one run directory and rank 0 the files covering them all,
// the same bytes as one process would write. The summary returned is rank 0's; the other
// ranks get an empty one (they need not read every episode's mark again).
RunSummary run_episodes(const RunConfig& config);

// Which of `parts` processes runs each episode (--shard, MPI ranks): the episodes grouped by
// house (in order of first appearance), cut into `parts` runs of equal length (within one).
// Each process gets the same share and builds only the houses in its run, at most two of them
// shared with a neighbour; the navmesh and maps of a house cost more than a short episode.
// Depends on the episodes alone, so every rank and merge_runs agree.
std::vector<int> share_out(const std::vector<Episode>& episodes, int parts);
// The positions of the episodes share_out gives to `part`, in file order.
std::vector<size_t> share_of(const std::vector<Episode>& episodes, int parts, int part);

// Merges the complete shards of one run (every I of --shard I/N, each its own directory, one
// configuration) into `out`: the run directory one process would have written, but for the
// timings and the merge's record in run.json. Throws Error in one line for a shard that is
// missing, doubled, incomplete or of another configuration, or an episode in two shards; `out`
// must be absent or empty and is written under a temporary name.
RunSummary merge_runs(const std::vector<std::filesystem::path>& shards,
                      const std::filesystem::path& out);

// metrics.jsonl, summary.json and summary.md of a run's episodes (their metrics lines, in
// file order) in `dir`; the configuration names the agent, navigator, episodes and houses.
RunSummary write_run_summaries(const RunConfig& config, const std::filesystem::path& dir,
                               const std::vector<Episode>& episodes,
                               const std::vector<std::string>& lines);
// A sibling of `dir` for a replacement being written or an old run being removed: hidden,
// and named by process, so that two runs never share one.
std::filesystem::path run_sibling(const std::filesystem::path& dir, const char* what);
// Moves the finished run `work` to `out`, and only then removes the old run.
void replace_run_directory(const std::filesystem::path& work, const std::filesystem::path& out);

// The SHA-256 of bytes, in lowercase hex.
std::string sha256_hex(const std::string& bytes);
// The SHA-256 of the sources this build was made from (sim, render, agent, viewer; made at
// build time by cmake/code_hash.cmake): a run resumes only with the code that began it.
std::string code_sha256();

// Everything that changes a run's results, as named fields in a fixed order: the preset,
// the navigator (where the preset has one), the model files and the episodes file and the
// house plans it uses by SHA-256 of their bytes, the renderer and sensor resolution, the
// seed, the record version and the code (code_sha256). Not the thread count, --max-episodes
// or the video settings: they change no episode.
struct RunBinding {
  std::vector<std::pair<std::string, std::string>> fields;
  // A short hash of the fields: eval names its run directories with it.
  std::string key() const;
};
// Checks the options and inputs (as run_episodes does before any work) and binds them.
RunBinding bind_run(const RunConfig& config);

// Checks the options that need no file: threads, --max-episodes, renderer, resolution, video.
// Throws UsageError naming the option.
void check_run_options(const RunConfig& config);
// The renderer a run uses; throws UsageError for an unknown one, or none for an agent that
// sees images.
std::string resolve_renderer(const std::string& renderer, const AgentOptions& agent);

class EpisodePublisher;

// One episode of an agent preset, recorded step by step (the agent's debug state included),
// and published after each step where `publisher` is given. The record's renderer is left at
// its default.
EpisodeRecord run_episode(const House& house, const Episode& episode, const AgentOptions& agent,
                          uint64_t seed, Sensors* sensors = nullptr,
                          EpisodePublisher* publisher = nullptr);

// The houses directory a run used, from its run.json; throws Error naming the file.
std::string run_houses_dir(const std::filesystem::path& run_dir);
// The run's preset, from its run.json; throws Error naming the file.
std::string run_preset(const std::filesystem::path& run_dir);

// One episode's record from a run directory. Throws Error in one line when the directory is
// not a run or the run has no such episode (naming a few it has).
EpisodeRecord load_run_record(const std::filesystem::path& run_dir, const std::string& episode_id);

}  // namespace unscene
