#include "agent/evidence_map.h"

#include <array>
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

namespace {

// Every stride-th depth pixel that hits something below the obstacle top, as the point it
// shows in the agent's frame: visit(pixel index, ahead, right, height above the floor).
template <typename Visit>
void for_each_view_point(const std::vector<float>& depth, int width, int height,
                         const ViewGeometry& v, Visit visit) {
  const double tan_h = std::tan(v.hfov_deg * M_PI / 360.0);
  const double tan_v = tan_h * height / width;
  for (int y = v.stride / 2; y < height; y += v.stride) {
    const double sy = (1.0 - 2.0 * (y + 0.5) / height) * tan_v;
    for (int x = v.stride / 2; x < width; x += v.stride) {
      const size_t pixel = static_cast<size_t>(y) * width + x;
      const float d_norm = depth[pixel];
      if (d_norm <= 0 || d_norm >= v.usable_depth) continue;
      const double d = d_norm * v.max_depth;  // z-depth: the distance ahead
      const double above_floor = v.sensor_height + d * sy;
      if (above_floor > v.obstacle_top) continue;
      const double sx = (2.0 * (x + 0.5) / width - 1.0) * tan_h;
      visit(pixel, d, d * sx, above_floor);
    }
  }
}

}  // namespace

void EvidenceMap::add_view(const std::vector<float>& depth, int width, int height,
                           const std::vector<uint8_t>& labels, int labels_size,
                           const Eigen::Vector2d& gps, double compass, const ViewGeometry& v) {
  for_each_view_point(
      depth, width, height, v, [&](size_t pixel, double ahead, double right, double above_floor) {
        const size_t y = pixel / width, x = pixel % width;
        const int label = labels[y * labels_size / height * labels_size + x * labels_size / width];
        add_point(from_agent_frame(gps, compass, {ahead, right}), above_floor > v.floor_height,
                  label);
      });
}

ViewCells project_view(const std::vector<uint8_t>& rgb, const std::vector<float>& depth, int width,
                       int height, int cells, double crop_size_m, const ViewGeometry& v) {
  const double cell_m = crop_size_m / cells;
  const size_t plane = static_cast<size_t>(cells) * cells;
  // Per cell and kind (floor, obstacle): the point count and the colour sums.
  std::vector<std::array<int, 4>> sums(2 * plane, std::array<int, 4>{});
  for_each_view_point(
      depth, width, height, v, [&](size_t pixel, double ahead, double right, double above_floor) {
        // The inverse of ego_crop_point's cell centres: row 0 farthest ahead,
        // column 0 left.
        const int row = static_cast<int>(std::floor(cells / 2.0 - ahead / cell_m));
        const int col = static_cast<int>(std::floor(cells / 2.0 + right / cell_m));
        if (row < 0 || col < 0 || row >= cells || col >= cells) return;
        const size_t kind = above_floor > v.floor_height ? 1 : 0;
        std::array<int, 4>& sum = sums[kind * plane + static_cast<size_t>(row) * cells + col];
        ++sum[0];
        for (int c = 0; c < 3; ++c) sum[1 + c] += rgb.empty() ? 0 : rgb[pixel * 3 + c];
      });
  ViewCells out;
  out.geometry.assign(plane, 0);
  out.colour.assign(kViewColourChannels * plane, 0);
  for (size_t i = 0; i < plane; ++i) {
    const int floor = sums[i][0], obstacle = sums[plane + i][0];
    if (floor + obstacle > 0) out.geometry[i] = obstacle > floor ? 2 : 1;
    for (size_t kind = 0; kind < 2; ++kind) {
      const std::array<int, 4>& sum = sums[kind * plane + i];
      if (sum[0] == 0) continue;
      for (int c = 0; c < 3; ++c)
        out.colour[(kind * 3 + c) * plane + i] =
            static_cast<uint8_t>((sum[1 + c] + sum[0] / 2) / sum[0]);
    }
  }
  return out;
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
