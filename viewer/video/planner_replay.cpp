#include "viewer/video/planner_replay.h"

#include <algorithm>
#include <cassert>

#include "agent/presets.h"
#include "sim/error.h"

namespace unscene {

std::optional<PlannerRun> planner_run_of(const RunFile& run, const std::string& source) {
  if (!run.binding) return std::nullopt;  // an older unscene's run, or an external agent's
  auto field = [&](const char* name) -> std::optional<std::string> {
    for (const auto& [key, value] : *run.binding)
      if (key == name) return value;
    return std::nullopt;
  };
  const auto agent = field("agent"), nav = field("nav"), resolution = field("resolution");
  if (!agent || !nav || *nav != "planner") return std::nullopt;
  const std::vector<std::string> presets = preset_names();
  if (std::find(presets.begin(), presets.end(), *agent) == presets.end()) return std::nullopt;
  PlannerRun planner;
  if (resolution) {
    size_t used = 0;
    int side = 0;
    try {
      side = std::stoi(*resolution, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != resolution->size() || side < 1 || side > 4096)
      throw Error(source + ": binding field 'resolution' must be a number in [1, 4096], not '" +
                  resolution->substr(0, 16) + "'");
    planner.resolution = side;
  }
  return planner;
}

PlannerReplay::PlannerReplay(const Scene& scene, const EpisodeRecord& record, const PlannerRun& run)
    : record_(record),
      run_(run),
      observed_(record.steps.front().pose),
      recorded_(record.episode.start_pose()),
      planner_(run.settings),
      grid_(planner_.grid()),
      cells_(planner_.cells()) {
  assert(!record.steps.empty());
  CameraSettings camera;
  camera.width = camera.height = run.resolution;
  camera.hfov_deg = run.settings.hfov_deg;
  camera.sensor_height = run.settings.sensor_height;
  camera.max_depth = run.settings.max_depth;
  renderer_ = make_renderer(record.renderer, scene, camera);
}

PlannerReplay::~PlannerReplay() = default;

int PlannerReplay::acted_step(int frame_step) const {
  // The agent acts at every pose but the last (its action is the next step's).
  const int last_acted = std::max(0, static_cast<int>(record_.steps.size()) - 2);
  return std::clamp(frame_step, 0, last_acted);
}

uint8_t PlannerReplay::cell_at(double x, double z) const {
  const Eigen::Vector2d gps = observed_.from_world(Vec3(x, 0, z));
  const Cell c = grid_.world_to_cell(Vec2(gps.x(), gps.y()));
  return grid_.in_bounds(c) ? cells_[grid_.index(c)] : 0;
}

const std::vector<Vec3>& PlannerReplay::replayed_plan(int step) const {
  static const std::vector<Vec3> none;
  return step >= 0 && step < static_cast<int>(plans_.size()) ? plans_[step] : none;
}

void PlannerReplay::act_at(int j, const Frame* depth) {
  const StepRecord& here = record_.steps[j];
  Observation o;
  if (!depth || depth->width != run_.resolution || depth->height != run_.resolution) {
    renderer_->render(here.pose, depth_);
    depth = &depth_;
  }
  o.width = depth->width, o.height = depth->height;
  o.depth = depth->depth;
  o.gps = observed_.from_world(here.pose.position);
  o.compass = observed_.compass(here.pose.yaw);
  o.target = record_.episode.target;
  o.previous_action = here.action;
  o.step = j;
  // The point the agent sent its planner to from this pose: recorded with the next step.
  const StepRecord& next = record_.steps[std::min<size_t>(j + 1, record_.steps.size() - 1)];
  const std::optional<Vec3> goal = next.predicted_point ? next.predicted_point : next.waypoint;
  const std::vector<uint8_t> before = planner_.cells();
  planner_.act(o, goal ? recorded_.from_world(*goal) : o.gps);
  const std::vector<uint8_t>& after = planner_.cells();
  std::vector<Change>& changed = changes_.emplace_back();
  for (size_t i = 0; i < after.size(); ++i)
    if (after[i] != before[i]) changed.push_back({static_cast<uint32_t>(i), before[i], after[i]});
  // The plan as the recorder keeps it: thinned to kMaxPlanPoints, in the world frame.
  AgentDebug debug;
  planner_.describe(debug);
  std::vector<Vec3>& plan = plans_.emplace_back();
  const size_t n = debug.plan.size(), keep = std::min(n, kMaxPlanPoints);
  for (size_t i = 0; i < keep; ++i)
    plan.push_back(recorded_.to_world(debug.plan[keep == 1 ? 0 : i * (n - 1) / (keep - 1)]));
}

void PlannerReplay::seek(int frame_step, const Frame* depth_of_step) {
  const int step = acted_step(frame_step);
  if (step != frame_step) depth_of_step = nullptr;  // that depth is of a pose it never acted at
  while (static_cast<int>(changes_.size()) <= step) {
    const int j = static_cast<int>(changes_.size());
    act_at(j, j == step ? depth_of_step : nullptr);
  }
  for (; step_ < step; ++step_)
    for (const Change& c : changes_[step_ + 1]) cells_[c.cell] = c.after;
  for (; step_ > step; --step_)
    for (const Change& c : changes_[step_]) cells_[c.cell] = c.before;
}

}  // namespace unscene
