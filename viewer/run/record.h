// Episode records: everything a picture of an episode needs, written by `unscene run` and
// read back by the composer, so every frame can be drawn again without the agent
// (docs/formats.md). In episodes/<id>/:
//   episode.json   the episode, the renderer the run used, the final metrics
//   steps.jsonl    one line per step: pose, action, collision, distance, the agent's debug
//   beliefs.bin    (when the agent has a mapper) quantised, compressed belief maps per step
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agent/agent.h"
#include "sim/episode.h"
#include "sim/metrics.h"
#include "sim/topdown.h"

namespace unscene {

struct StepRecord {
  int t = 0;
  Pose pose;
  std::optional<Action> action;  // none at t = 0
  bool collided = false;
  double geodesic_distance = 0;  // to the target region
  std::optional<RoomType> room_type;
  std::optional<Vec3> predicted_point;
  std::optional<Vec3> waypoint;
  std::vector<Vec3> plan;  // the path the agent meant to follow (its planner's), at most 24 points
  std::optional<double> map_iou;  // the belief maps' mIoU against the true crops, percent
  // An external agent's own per-step values (the Recorder's debug scalars), plotted by the
  // viewer; at most kMaxScalars, names of 1 to 64 characters, finite values.
  std::vector<std::pair<std::string, double>> scalars;
};
inline constexpr int kMaxScalars = 32;
inline constexpr size_t kMaxPlanPoints = 24;

// A record's own top-down map, for an episode of a house unscene does not have (a record
// written by another simulator, docs/formats.md): episode.json's `topdown`.
struct RecordedTopDown {
  std::string file = "topdown.npy";   // in the episode's directory
  double origin_x = 0, origin_z = 0;  // world (x, z) of cell (0, 0)'s corner
  double metres_per_cell = 0.05;
};

struct EpisodeRecord {
  Episode episode;
  std::string renderer = "gl";  // the back-end pictures are drawn with
  // Set for a record of a house unscene does not have: the frames are drawn from this map,
  // and the RGB view from the record's own rgb/NNNN.png where it has them.
  std::optional<RecordedTopDown> topdown;
  std::vector<StepRecord> steps;
  std::vector<std::optional<BeliefMaps>> beliefs;  // per step, or empty
  EpisodeMetrics metrics;
};

std::string steps_to_jsonl(const std::vector<StepRecord>& steps);

// One episode's metrics as one JSON line (metrics.jsonl), and back.
std::string metrics_to_json_line(const std::string& episode_id, const std::string& scene_id,
                                 RoomType target, const EpisodeMetrics& m);
// Checks every field's type and range; throws Error prefixed with `where` (the file, and the
// line where there is one).
EpisodeMetrics metrics_from_json_line(const std::string& line,
                                      const std::string& where = "metrics line");

// Belief maps of a whole episode: a small header, then per step, per type, the planes
// P(inside the house) and P(type r) quantised to 1/63 and deflated (docs/formats.md).
std::string encode_beliefs(const std::vector<std::optional<BeliefMaps>>& beliefs);
std::vector<std::optional<BeliefMaps>> decode_beliefs(const std::string& bytes,
                                                      const std::string& source);

// Writes the three files atomically; episode.json last.
void save_record(const EpisodeRecord& record, const std::filesystem::path& dir,
                 const std::string& metrics_line);
// Checks the record's `format` and `version`, and every field's type and range
// (docs/formats.md): positions within 1e4 m, steps numbered 0, 1, 2, ... one a line, known
// actions (none at t = 0 only), known room types. Throws Error naming the file, the line
// and the problem.
EpisodeRecord load_record(const std::filesystem::path& dir);

// A record file's bytes, or std::nullopt when there is no such file.
using RecordFileReader =
    std::function<std::optional<std::string>(const std::filesystem::path& path)>;
// load_record with every file read through `read`: the web viewer's reader checks, on the
// file it opened, that it lies inside its run, so no file is read by a second lookup of its
// name after the check.
EpisodeRecord load_record(const std::filesystem::path& dir, const RecordFileReader& read);

// The file name of step N's picture in a record's per-step folders (rgb/, images/<name>/):
// NNNN.png.
std::string step_png(int step);

// The top-down maps of a record's own map (record.topdown, the file in `episode_dir`): a
// uint8 NPY array of rows x cols, each cell the room type (0-10, docs/formats.md) where it
// is navigable floor, 128 + the type where it is in a room but not navigable, 255 outside
// the house. One room per type. Throws Error naming the file and the problem.
TopDownMaps load_recorded_topdown(const std::filesystem::path& episode_dir,
                                  const RecordedTopDown& topdown,
                                  const RecordFileReader& read = {});

// The parts of load_record, on text already read (for the fuzzers and the corpus test):
// episode.json into the episode, renderer and metrics of a record; steps.jsonl into its
// steps. `source` names the file in errors.
EpisodeRecord parse_episode_file(const std::string& text, const std::string& source);
std::vector<StepRecord> parse_steps(const std::string& text, const std::string& source);

}  // namespace unscene
