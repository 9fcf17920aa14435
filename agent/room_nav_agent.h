// The paper's agent (section 4): a mapper's belief maps every step, a point predicted
// from them every `every` steps (k = 6) until `freeze_after` steps (K = 60), after which
// the point is fixed, and a point navigator that walks to it and calls STOP there.
// Without a mapper the predictor gets no maps (the paper's point-prediction baseline).
//
// Beyond the paper, an agent with a mapper may check its stops (StopCheck): where it has
// seen, its maps are its perception, so before it calls STOP it looks at the belief of the
// target type under its own feet, and goes on when its maps say it stands elsewhere.
#pragma once

#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "agent/agent.h"
#include "agent/mapper.h"
#include "agent/navigator.h"
#include "agent/point_predictor.h"

namespace unscene {

struct PointSchedule {
  int every = 6;
  int freeze_after = 60;
  // Beyond the paper: an agent that has stayed within `stuck_radius` of one place for
  // `stuck_steps` steps keeps its point for the next `hold_steps` steps, predicting none
  // (0: never). The point is predicted from the egocentric crop and view, which turning on
  // the spot changes; two candidate rooms can then win in turn, each turning the agent back
  // towards the other, to the end of the episode.
  int hold_steps = 0;
  int stuck_steps = 48;  // most agents look around on the spot for their first 24 steps
  double stuck_radius = 0.5;
  // Whether the point is predicted again at `step`.
  bool due(int step) const { return step % every == 0 && step < freeze_after; }
};

struct StopCheck {
  bool enabled = false;
  // A STOP is refused where the maps give the target type less than this under the agent.
  float refuse_below = 0.5f;
  // Cells this near a refused stop leave the target class before the next point is predicted.
  double exclusion_radius = 2.0;
  // After this many refusals a STOP is honoured.
  int max_refusals = 20;
  // The agent stops on its way, before its navigator arrives, where the maps give the target
  // type at least this under it (above 1: never).
  float stop_above = 2.0f;
  // A stop the check lets through is made this deep inside the room as the maps draw it
  // (every cell within this of the agent at refuse_below or more; 0: off): an agent nearer
  // the room's edge first walks to the nearest place that deep within `settle_reach`, for at
  // most `settle_steps` steps. Success needs the agent 0.2 m inside the room, and the maps
  // draw its edge to a cell (0.41 m).
  double inside_margin = 0;
  double settle_reach = 2.0;
  int settle_steps = 20;
};

// The mean belief of `target`'s room class over the four cells around the crop's centre,
// where the agent stands.
float target_belief_here(const BeliefMaps& beliefs, RoomType target);

// Where an agent about to stop should stand instead, in the episode frame: the nearest crop
// cell centre within `reach` of it whose cells within `margin` (at least 0.3 m, so that the
// four under the agent count) all give the target type's room class `threshold` or more.
// Nothing when the agent stands that deep already, or no such cell lies in reach.
std::optional<Eigen::Vector2d> deeper_inside(const BeliefMaps& beliefs, RoomType target,
                                             const Eigen::Vector2d& gps, double compass,
                                             float threshold, double margin, double reach);

// The maps with the target type's room class moved to class 1 ("house, not the target")
// in every cell within `radius` of one of `places` (episode frame), seen from the agent.
BeliefMaps exclude_places(const BeliefMaps& beliefs, RoomType target, const Eigen::Vector2d& gps,
                          double compass, const std::vector<Eigen::Vector2d>& places,
                          double radius);

// The points a RoomNav agent walks to, without its navigator: the mapper's maps every step,
// and the point predicted from them on the schedule (and at the first step). `train policy
// --finetune-on` trains a point-goal policy on them (agent/ppo.h). Stop checks are the
// agent's, not the tracker's.
class PointTracker {
 public:
  PointTracker(std::unique_ptr<Mapper> mapper, std::unique_ptr<PointPredictor> predictor,
               PointSchedule schedule = {})
      : mapper_(std::move(mapper)), predictor_(std::move(predictor)), schedule_(schedule) {}

  void reset();
  // After observation `o`: the point to walk to (episode frame).
  const Eigen::Vector2d& update(const Observation& o);

 private:
  std::unique_ptr<Mapper> mapper_;
  std::unique_ptr<PointPredictor> predictor_;
  PointSchedule schedule_;
  std::optional<Eigen::Vector2d> point_;
  std::optional<BeliefMaps> beliefs_;
};

class RoomNavAgent : public Agent {
 public:
  RoomNavAgent(std::unique_ptr<Mapper> mapper, std::unique_ptr<PointPredictor> predictor,
               std::unique_ptr<Navigator> navigator, PointSchedule schedule = {},
               StopCheck stop_check = {})
      : mapper_(std::move(mapper)),
        predictor_(std::move(predictor)),
        navigator_(std::move(navigator)),
        schedule_(schedule),
        check_(stop_check) {}

  void reset(const Observation&) override;
  Action act(const Observation& o) override;
  AgentDebug debug() const override;

 private:
  Eigen::Vector2d predict(const Observation& o) const;
  // The navigator would stop here: the stop check's say (refuse, settle deeper, or STOP).
  Action checked_stop(const Observation& o);
  // A step of the last ones into the room; STOP when the navigator arrives or they run out.
  Action settle(const Observation& o);
  // Whether the point is held at this step (PointSchedule::hold_steps), after noting where
  // the agent stands.
  bool holds_point(const Observation& o);

  std::unique_ptr<Mapper> mapper_;
  std::unique_ptr<PointPredictor> predictor_;
  std::unique_ptr<Navigator> navigator_;
  PointSchedule schedule_;
  StopCheck check_;
  std::optional<Eigen::Vector2d> point_;
  std::optional<BeliefMaps> beliefs_;
  std::vector<Eigen::Vector2d> refused_;   // where STOPs were refused, episode frame
  std::optional<Eigen::Vector2d> settle_;  // where it walks before it stops, episode frame
  int settle_left_ = 0;
  std::deque<Eigen::Vector2d> recent_;  // where it stood, the last stuck_steps + 1 steps
  int hold_until_ = -1;                 // the point is held before this step
};

}  // namespace unscene
