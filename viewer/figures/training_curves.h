// Learning curves of navigation policies (`unscene figure training-curves`): the logs that
// `unscene train policy` writes beside its model (MODEL.pt.log.jsonl, one JSON object per
// update) read into curves, and drawn as one page figure of two panels, a metric against
// frames and against wall-clock minutes, so that one training can be compared with another
// at equal experience and at equal time. Where a log records its phase, the end of
// imitation (behaviour cloning and DAgger) and the start of PPO is marked on its curve.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace unscene {

// One logged update: the cumulative frames and seconds, and the metric drawn.
struct TrainingPoint {
  int64_t frames = 0;
  double seconds = 0;
  double value = 0;
  bool imitation = false;  // "phase" is "imitation" (false also where no phase is logged)
};

// One training's log as a curve.
struct TrainingCurve {
  std::string label;
  std::string path;
  std::vector<TrainingPoint> points;  // in the log's order
  bool has_phase = false;             // some line records its "phase"
  // The index of the last imitation update before the first PPO one, or -1 where the log
  // has no imitation-to-PPO switch.
  int switch_index = -1;
};

// Reads the log at `path`; `metric` names the field drawn ("spl", "success" or "reward").
// Throws Error naming the file, and the line (PATH:LINE) where a line is not a JSON
// object or lacks a finite "frames", "seconds" or metric (spl and success in [0, 1]).
TrainingCurve read_training_curve(const std::string& path, const std::string& label,
                                  const std::string& metric);

struct TrainingCurvesFigure {
  std::vector<std::string> logs;  // LABEL=PATH, one per curve (at most 8)
  std::string metric = "spl";     // spl, success or reward
  std::string out;                // BASE: writes BASE.pdf, BASE.svg and BASE.png
};

// Reads every log (UsageError for a malformed LABEL=PATH or metric, Error for a bad log),
// then writes the figure; returns the base path written (without the extension).
std::filesystem::path draw_training_curves_figure(const TrainingCurvesFigure& figure);

}  // namespace unscene
