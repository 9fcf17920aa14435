// The depth planner's occupancy grid of any step of a record, which the record does not keep:
// a DepthPlanner (agent/depth_planner.h) is driven again over the observations of the recorded
// poses (depth re-rendered with the run's renderer at the run's resolution, GPS and compass in
// the episode frame as Env makes them), towards the points the record says it was given. The
// planner is deterministic, so the grid at a step is the grid the run's planner held there.
//
// It runs forward once over the record, as far as frames ask, keeping per step the cells that
// step changed (a cell only ever goes unknown -> free -> occupied); any step's grid is then
// reached from any other by setting or undoing those changes, so scrubbing back costs no
// rendering and sequential rendering stays linear.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/depth_planner.h"
#include "render/renderer.h"
#include "sim/episode_frame.h"
#include "sim/scene.h"
#include "viewer/run/record.h"
#include "viewer/run/run_files.h"

namespace unscene {

// What a run's planner was: present only for runs whose point navigator was the depth planner.
struct PlannerRun {
  int resolution = 256;  // the sensors' side, pixels (run.json's binding)
  DepthPlannerSettings settings;
};

// The PlannerRun of a run from its run.json, or nullopt when its navigator was not the depth
// planner: a built-in preset with a navigator and `nav` planner in the binding. Runs of an
// older unscene (no binding) and external agents' runs have none. Throws Error for a resolution
// that is not a number in [1, 4096], naming `source`.
std::optional<PlannerRun> planner_run_of(const RunFile& run, const std::string& source);

class PlannerReplay {
 public:
  // `renderer` is the record's back-end (gl or embree); throws Error if it does not start.
  PlannerReplay(const Scene& scene, const EpisodeRecord& record, const PlannerRun& run);
  ~PlannerReplay();

  // The step whose grid frame `frame_step` shows: the planner acts at every pose but the
  // last, which shows the grid of the last pose it acted at.
  int acted_step(int frame_step) const;
  // Moves the grid to the planner's after it acted at pose acted_step(frame_step).
  // `depth_of_step`, when given, is the depth of pose `frame_step` rendered already (the
  // composer's own view); it saves one rendering where it has the run's resolution.
  void seek(int frame_step, const Frame* depth_of_step = nullptr);
  int step() const { return step_; }

  const MapGrid& grid() const { return grid_; }
  // 0 unknown, 1 free, 2 occupied (DepthPlanner::cells()), as of step().
  const std::vector<uint8_t>& cells() const { return cells_; }
  // The planner's cell under a world point (x, z); 0 off its grid.
  uint8_t cell_at(double x, double z) const;
  // The plan the replayed planner made at pose `step` (world frame, the recorder's thinning),
  // for checking a replay against its record; empty for a step not yet replayed.
  const std::vector<Vec3>& replayed_plan(int step) const;

 private:
  struct Change {
    uint32_t cell;
    uint8_t before, after;
  };
  void act_at(int step, const Frame* depth);

  const EpisodeRecord& record_;
  PlannerRun run_;
  EpisodeFrame observed_;  // the frame of the observations' GPS: Env's start, on the navmesh
  EpisodeFrame recorded_;  // the frame the recorder converted points with: the episode's start
  DepthPlanner planner_;
  std::unique_ptr<Renderer> renderer_;
  Frame depth_;
  MapGrid grid_;
  std::vector<uint8_t> cells_;                // the grid at step_
  std::vector<std::vector<Change>> changes_;  // per replayed step: what its act changed
  std::vector<std::vector<Vec3>> plans_;      // per replayed step: the plan made there
  int step_ = -1;
};

}  // namespace unscene
