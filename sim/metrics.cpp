#include "sim/metrics.h"

#include <algorithm>

namespace unscene {

std::string_view name_of(Outcome outcome) {
  switch (outcome) {
    case Outcome::success: return "success";
    case Outcome::near_target: return "near_target";
    case Outcome::wrong_room: return "wrong_room";
    case Outcome::elsewhere: return "elsewhere";
    case Outcome::stuck: return "stuck";
    case Outcome::timeout: return "timeout";
    case Outcome::agent_error: return "agent_error";
  }
  return "timeout";
}

EpisodeMetrics compute_metrics(const std::vector<TrajectoryStep>& trajectory, double l,
                               bool success, double final_distance,
                               std::optional<RoomType> stopped_in) {
  EpisodeMetrics m;
  m.geodesic_distance = l;
  m.final_distance = final_distance;
  m.stopped_in = stopped_in;
  for (size_t i = 1; i < trajectory.size(); ++i) {
    const Vec3 d = trajectory[i].pose.position - trajectory[i - 1].pose.position;
    m.path_length += d.norm();
    m.collisions += trajectory[i].collided;
  }
  m.steps = static_cast<int>(trajectory.size()) - 1;
  m.called_stop = m.steps > 0 && trajectory.back().action == Action::stop;
  m.success = m.called_stop && success;
  m.spl = room_nav_spl(m.success, l, m.path_length);
  if (m.success) {
    m.outcome = Outcome::success;
  } else if (m.called_stop) {
    if (final_distance <= 1.0) {
      m.outcome = Outcome::near_target;
    } else if (stopped_in && is_target(*stopped_in)) {
      m.outcome = Outcome::wrong_room;
    } else {
      m.outcome = Outcome::elsewhere;
    }
  } else {
    // Stuck: at least half of the last kStuckWindow actions collided and the agent moved
    // less than 0.5 m over them.
    const int window = std::min<int>(kStuckWindow, m.steps);
    int collided = 0;
    for (int i = 0; i < window; ++i) collided += trajectory[trajectory.size() - 1 - i].collided;
    const double moved = window > 0 ? (trajectory.back().pose.position -
                                       trajectory[trajectory.size() - 1 - window].pose.position)
                                          .norm()
                                    : 0;
    m.outcome = window == kStuckWindow && 2 * collided >= window && moved < 0.5 ? Outcome::stuck
                                                                                : Outcome::timeout;
  }
  return m;
}

double confusion_miou(const std::array<int64_t, 9>& c) {
  double iou = 0;
  for (int k = 0; k < 3; ++k) {
    double row = 0, col = 0;
    for (int j = 0; j < 3; ++j) row += c[k * 3 + j], col += c[j * 3 + k];
    const double tp = c[k * 3 + k];
    if (row + col - tp > 0) iou += tp / (row + col - tp);
  }
  return 100 * iou / 3;
}

}  // namespace unscene
