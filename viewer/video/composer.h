// The frame composer: from an episode record and its house, the description of the frame of
// any step, in the paper's trajectory-video layout (docs/video.md):
//   row 1: RGB view | allocentric map | egocentric map | status
//   row 2: the five ground-truth ego crops        row 3: the five predicted belief maps
//   a legend; the target's column is marked; a collision draws a translucent red border;
//   the final frame (index steps.size()) repeats the last step with the episode's metrics.
// Everything is drawn from the record: the RGB view is re-rendered from the recorded pose,
// the fog of war re-accumulated from the recorded poses.
// Optional panels (FrameLayout, viewer/video/frame_layout.h) form a row under row 1: the depth
// image of the step, re-rendered as the RGB view is, and the depth planner's occupancy grid as
// the planner held it at the step, replayed from the record (PlannerReplay), with the plan and
// waypoint it made there; a legend beside them. The points panel (the paper's last panel of
// row 1) ends row 1: P_GT and the predicted point on the whole house's top-down map.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/embree_scene.h"
#include "render/fog_of_war.h"
#include "render/renderer.h"
#include "sim/house.h"
#include "sim/topdown.h"
#include "viewer/run/record.h"
#include "viewer/video/frame.h"
#include "viewer/video/frame_layout.h"
#include "viewer/video/map_svg.h"
#include "viewer/video/planner_replay.h"

namespace unscene {

struct ComposerSettings {
  int scale = 1;  // every panel at this multiple of its size (paper figures)
  int render_threads = 1;
  bool planner = true;  // the planner's layer: its planned path and waypoint, where recorded
  // Another run's record of the same episode, overlaid on the allocentric map: both paths in
  // the trajectories figure's run colours (this one's first), and its predicted point.
  const EpisodeRecord* overlay = nullptr;
  FrameLayout layout = {};  // which panels; the default is the paper's layout
  // Set for runs whose navigator was the depth planner (planner_run_of): the occupancy panel
  // replays it. Without it the panel says the run has no depth planner.
  std::optional<PlannerRun> planner_run = std::nullopt;
};

class Composer {
 public:
  Composer(const House& house, const EpisodeRecord& record, const ComposerSettings& settings = {});
  // The bytes of the record's own RGB view of step N (rgb/NNNN.png), or nullopt.
  using ViewReader = std::function<std::optional<std::string>(int step)>;
  // Without a scene (a record of a house unscene does not have, with its own top-down map):
  // no fog of war, and the RGB view from `views` where the record has one, else a grey
  // panel that says the record has none.
  Composer(const Scene* scene, const TopDownMaps& maps, const EpisodeRecord& record,
           const ComposerSettings& settings = {}, ViewReader views = {});
  ~Composer();

  int width() const { return width_; }
  int height() const { return height_; }
  // Frames 0 .. steps.size() - 1 show the steps; frame steps.size() is the final frame.
  int frame_count() const { return static_cast<int>(record_.steps.size()) + 1; }
  FrameDescription describe(int frame);
  // The allocentric map's panel (the SVG export draws what lies in it); empty when the layout
  // has no map.
  Box map_panel() const;
  // Frame N's allocentric map (its "map" layer) as regions of cells, for the SVG export: each
  // room's cells in its floor colour, then the room's obstacles and its unseen cells in theirs,
  // the colours of the raster.
  MapCells map_cells(int frame);

 private:
  struct Layout;
  // Where a world point falls on the allocentric map, or on another panel of the map's size
  // and scale (the occupancy grid's).
  Eigen::Vector2d map_to_panel(const Vec3& world, const Box* panel = nullptr) const;
  // A scale bar of a round length in the panel's bottom-left corner.
  void scale_bar(FrameDescription& f, const Box& panel, double pixels_per_metre) const;
  void advance_fog(int step);
  // The planner's row: the depth image and the occupancy grid, and their legend.
  // `rendered`: frame_ holds this step's view.
  void describe_planner_row(FrameDescription& f, int k, bool rendered);
  // The points panel: P_GT and the step's predicted point on the top-down map.
  void describe_points(FrameDescription& f, const StepRecord& step) const;
  // The record's own RGB view of a step, when it has one.
  std::optional<Image> recorded_view(int step) const;

  const EpisodeRecord& record_;
  ComposerSettings settings_;
  int width_ = 0, height_ = 0;
  std::unique_ptr<Layout> layout_;
  const TopDownMaps& maps_;
  Image base_map_;                       // rooms tinted, obstacles dark; one pixel per map cell
  std::unique_ptr<EmbreeScene> embree_;  // none without a scene
  std::unique_ptr<FogOfWar> fog_;  // run forward over the record once, step by step, as frames ask
  std::vector<std::vector<uint32_t>> first_seen_;  // per step: the cells it sees first
  std::vector<uint8_t> seen_;                      // the fog of war at seen_step_
  int seen_step_ = -1;
  std::unique_ptr<Renderer> renderer_;  // none without a scene
  ViewReader views_;
  Frame frame_;
  std::unique_ptr<PlannerReplay> replay_;  // the occupancy panel's, for depth-planner runs
  std::vector<int32_t> planner_cell_of_;   // per map cell: the planner's cell there, or -1
  bool has_plan_ = false;                  // some step recorded a plan or a waypoint
  bool oracle_point_ = true;  // every step's point is the aim point (an oracle's, not predicted)
};

// The whole house's map, a pixel a cell, as the allocentric map draws it before the fog of war:
// rooms tinted by type where navigable, darker where not, white outside (the live page's map
// to click on too).
Image house_map_image(const TopDownMaps& maps);
// The trajectory colour ramp (JET, as Habitat's) at t in [0, 1].
Color jet(double t);
// The depth panel's colour of a normalised depth (metres / max depth, clipped to [0, 1]): the
// perceptual viridis ramp, dark near, yellow far.
Color depth_color(double normalised);

}  // namespace unscene
