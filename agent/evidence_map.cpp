#include "agent/evidence_map.h"

#include <cmath>

#include "sim/episode_frame.h"

namespace unscene {

EvidenceMap::EvidenceMap(double half_extent_m, int crop_cells, double crop_size_m)
    : crop_cells_(crop_cells),
      cell_m_(crop_size_m / crop_cells),
      half_extent_m_(half_extent_m),
      side_(static_cast<int>(std::ceil(2 * half_extent_m / cell_m_))),
      cells_(static_cast<size_t>(side_) * side_) {}

void EvidenceMap::reset() { std::fill(cells_.begin(), cells_.end(), CellCounts{}); }

int EvidenceMap::index_of_point(const Eigen::Vector2d& p) const {
  const int i = static_cast<int>(std::floor((p.x() + half_extent_m_) / cell_m_));
  const int j = static_cast<int>(std::floor((p.y() + half_extent_m_) / cell_m_));
  if (i < 0 || j < 0 || i >= side_ || j >= side_) return -1;
  return i * side_ + j;
}

void EvidenceMap::add_point(const Eigen::Vector2d& point, bool occupied, int evidence) {
  // What is in no room is outside the house (the lawn through a window): it says nothing
  // about the house's free space or walls, and counting it as floor would grow the house.
  if (evidence == kNoRoomEvidence) return;
  const int index = index_of_point(point);
  if (index < 0) return;
  CellCounts& c = cells_[index];
  (occupied ? c.occupied : c.free) += 1;
  if (evidence >= 0) c.evidence[evidence] += 1;
}

void EvidenceMap::add_view(const std::vector<float>& depth, int width, int height,
                           const std::vector<uint8_t>& labels, int labels_size,
                           const Eigen::Vector2d& gps, double compass, const ViewGeometry& v) {
  const double tan_h = std::tan(v.hfov_deg * M_PI / 360.0);
  const double tan_v = tan_h * height / width;
  for (int y = v.stride / 2; y < height; y += v.stride) {
    const double sy = (1.0 - 2.0 * (y + 0.5) / height) * tan_v;
    const int label_row = y * labels_size / height;
    for (int x = v.stride / 2; x < width; x += v.stride) {
      const float d_norm = depth[static_cast<size_t>(y) * width + x];
      if (d_norm <= 0 || d_norm >= v.usable_depth) continue;
      const double d = d_norm * v.max_depth;  // z-depth: the distance ahead
      const double above_floor = v.sensor_height + d * sy;
      if (above_floor > v.obstacle_top) continue;
      const double sx = (2.0 * (x + 0.5) / width - 1.0) * tan_h;
      const Eigen::Vector2d point = from_agent_frame(gps, compass, {d, d * sx});
      const int label =
          labels[static_cast<size_t>(label_row) * labels_size + x * labels_size / width];
      add_point(point, above_floor > v.floor_height, label);
    }
  }
}

std::vector<float> EvidenceMap::ego_input(const Eigen::Vector2d& gps, double compass) const {
  const int n = crop_cells_;
  const size_t plane = static_cast<size_t>(n) * n;
  std::vector<float> out(kEvidenceChannels * plane, 0.f);
  for (int row = 0; row < n; ++row)
    for (int col = 0; col < n; ++col) {
      // Cell centres as sim/topdown.h's ego_crop_point lays them out.
      const double ahead = (n / 2.0 - 0.5 - row) * cell_m_;
      const double right = (col - (n / 2.0 - 0.5)) * cell_m_;
      const int index = index_of_point(from_agent_frame(gps, compass, {ahead, right}));
      if (index < 0) continue;
      const CellCounts& c = cells_[index];
      const float total = c.free + c.occupied;
      if (total <= 0) continue;
      const size_t at = static_cast<size_t>(row) * n + col;
      out[at] = 1;
      out[plane + at] = c.free / total;
      out[2 * plane + at] = c.occupied / total;
      float rooms = 0;
      for (int k = 0; k < kNoRoomEvidence; ++k) rooms += c.evidence[k];
      if (rooms <= 0) continue;
      for (int k = 0; k < kNoRoomEvidence; ++k) out[(3 + k) * plane + at] = c.evidence[k] / rooms;
    }
  return out;
}

}  // namespace unscene
