// Drawing an episode from its record: the video (and optionally the PNG frames) of
// `unscene run --video` and `unscene render`. Both go through here, so a re-rendered frame is
// the frame of the run.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "sim/house.h"
#include "viewer/run/record.h"
#include "viewer/video/frame_layout.h"
#include "viewer/video/planner_replay.h"

namespace unscene {

struct VideoOptions {
  int scale = 1;
  int fps = 10;
  int crf = 23;
  std::string preset = "superfast";
  bool frames = false;  // also frame_NNNN.png
  int threads = 1;      // encoder threads
  bool planner = true;  // the planner's layer (its path and waypoint) where recorded
  FrameLayout layout;   // --layout: the panels drawn (frame_layout.h)
};

// Throws UsageError naming the option when one is out of range: --scale in [1, 8], --fps in
// [1, 120], --crf in [0, 51], a known x264 --preset. Checked before any work starts.
void check_video_options(const VideoOptions& options);

// The depth planner of the run in run_dir (its run.json), for the occupancy panel; nullopt for
// runs of another navigator. Throws Error naming run.json when it cannot be read.
std::optional<PlannerRun> run_planner(const std::filesystem::path& run_dir);

// A record's own RGB views: episode_dir/rgb/NNNN.png of step N (docs/formats.md), read
// through `read` (the files themselves when it is empty).
std::function<std::optional<std::string>(int step)> recorded_views(
    const std::filesystem::path& episode_dir, RecordFileReader read = {});

// Draws run_dir/episodes/<id>/ into out_dir: video.mp4 and, with frames, frame_NNNN.png.
// `house` is the record's house; a record with its own top-down map (docs/formats.md)
// needs none (nullptr). Returns the number of frames.
int render_episode(const std::filesystem::path& run_dir, const std::string& episode_id,
                   const VideoOptions& options, const House* house,
                   const std::filesystem::path& out_dir = {});
// The same, with the house from the run's houses directory (run.json) when the record needs
// one. Throws Error in one line for a record that cannot be drawn.
int render_episode(const std::filesystem::path& run_dir, const std::string& episode_id,
                   const VideoOptions& options, const std::filesystem::path& out_dir = {});

}  // namespace unscene
