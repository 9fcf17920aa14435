// The paper's figures, drawn with Cairo (viewer/figures/figure_canvas.h) into OUT/NAME.pdf, .svg
// and .png. Each takes its inputs as the command line gives them, checks them first and throws
// Error in one line naming the file, run or episode at fault; each returns the base path
// it wrote (without the extension).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace unscene {

// Figure 2: the room-type densities of a set of houses, every kitchen bottom-left.
struct PriorsFigure {
  std::string houses;  // directory of plans
  std::string out;
  int cells = 48;
};
std::filesystem::path draw_priors_figure(const PriorsFigure& figure);

// The egocentric ground-truth crops of one pose, one per target type, beside the house
// from above with the crop's footprint, and the class legend.
struct CropsFigure {
  std::string house;     // FILE.house.json
  std::string position;  // X,Y,Z, or empty for a seeded random navigable point
  double yaw_deg = 0;
  uint64_t seed = 0;
  std::string out;
};
std::filesystem::path draw_crops_figure(const CropsFigure& figure);

// One episode as several runs walked it: the house from above with the target rooms
// tinted, each run's path, end and predicted points in its own colour, the start and P_GT.
struct TrajectoriesFigure {
  std::vector<std::string> runs;
  std::vector<std::string> labels;  // legend entries, one per run (default: the presets)
  std::string episode;
  std::string houses;  // default: the first run's
  std::string out;
};
std::filesystem::path draw_trajectories_figure(const TrajectoriesFigure& figure);
// Its legend without `labels`: each run's preset in the paper's words (`preset_labels`), and
// where runs share one, each also with the name that tells them apart: its eval's for an
// eval's EVAL/runs/PRESET-HASH, else its directory's, else the path as given.
std::vector<std::string> default_run_labels(const std::vector<std::string>& runs,
                                            const std::vector<std::string>& preset_labels);

// A still of the composed trajectory-video frame (viewer/video/composer.h) as vector graphics
// with its rasters at `scale` times the video's resolution.
struct FrameFigure {
  std::string run;
  std::string episode;
  int step = 0;  // 0 .. steps; the last is the final frame with the metrics
  int scale = 2;
  std::string houses;  // default: the run's
  std::string out;
};
std::filesystem::path draw_frame_figure(const FrameFigure& figure);

// The RoomNav-SPL figure: the geodesic distance field from the episode's start, the target
// rooms and their regions shrunk by the success margin, P_GT and the shortest path to it.
struct TargetPointFigure {
  std::string house;  // FILE.house.json
  std::string episode;
  std::string episodes;  // the episodes file holding it, or
  std::string run;       // a run directory holding it
  std::string out;
};
std::filesystem::path draw_target_point_figure(const TargetPointFigure& figure);

}  // namespace unscene
