// The anticipation mapper's memory, which learns nothing: an allocentric grid in the
// episode frame (registered by GPS and compass) that accumulates what the agent's sensors
// have shown it, and the egocentric crop of it that the completion net reads.
//
// Per cell it counts depth points on the floor (free), points of obstacles between the
// floor and the agent's height (occupied), and per-pixel room-type evidence projected with
// depth (the six classes of kEvidenceClasses). The same grid is filled two ways: from real
// observations (depth + a per-pixel room-type labelling, `add_view`), and, for training
// without rendering, from a house's top-down maps seen along a trajectory (agent/
// completion_data.h, `add_point`), so the completion net meets one input at both times.
//
// Cells are a crop cell's size (26 m / 64), so a crop cell reads about one memory cell.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "sim/geometry.h"
#include "sim/room_types.h"

namespace unscene {

// Room-type evidence classes: the five targets, any other room type, and "no room" (the
// outside seen through a window, the sky of a ray that hits nothing).
constexpr int kEvidenceClasses = 7;
constexpr int kOtherRoomEvidence = 5;
constexpr int kNoRoomEvidence = 6;
inline int evidence_class(RoomType type) {
  return is_target(type) ? index_of(type) : kOtherRoomEvidence;
}

// The completion net's input channels: explored, free fraction, occupied fraction, then the
// evidence class distribution of the kEvidenceClasses - 1 room classes.
constexpr int kEvidenceChannels = 3 + kEvidenceClasses - 1;

// The camera the agent's observations come from (ARCHITECTURE: Habitat's defaults).
struct ViewGeometry {
  double hfov_deg = 90;
  double sensor_height = 1.25;
  double max_depth = 10;
  double floor_height = 0.1;    // points below this, above the floor, are floor
  double obstacle_top = 1.5;    // points above the agent's height are ignored as obstacles
  double usable_depth = 0.985;  // normalised depth at or above this is treated as no hit
  int stride = 2;               // every stride-th depth pixel is projected
};

// One view alone, projected with its depth into an egocentric crop laid out as the
// ground-truth ego crops (agent at the centre heading up; sim/topdown.h): per cell its
// class, 0 for nothing seen, 1 for floor, 2 for an obstacle (more obstacle points than floor
// points), and the mean colour of the floor points and of the obstacle points in it (0
// where there are none). The aligned input of the paper's mapper (agent/nets.h,
// MapperConfig::aligned); no memory, no labels, no learning.
constexpr int kGeometryClasses = 3;
constexpr int kViewColourChannels = 6;  // floor R, G, B, obstacle R, G, B
struct ViewCells {
  std::vector<uint8_t> geometry;  // cells^2
  std::vector<uint8_t> colour;    // kViewColourChannels x cells^2, channel-major
};
// `rgb` is width x height x 3 (row-major, as Observation::rgb), `depth` width x height.
ViewCells project_view(const std::vector<uint8_t>& rgb, const std::vector<float>& depth, int width,
                       int height, int cells = 64, double crop_size_m = 26,
                       const ViewGeometry& view = {});

class EvidenceMap {
 public:
  // A square grid around the episode's start, `half_extent_m` on each side.
  explicit EvidenceMap(double half_extent_m = 40, int crop_cells = 64, double crop_size_m = 26);

  void reset();

  // One observation: depth (normalised, width x height) and per-pixel evidence classes on a
  // labels_size x labels_size grid covering the same image (nearest pixel), from an agent
  // at `gps` with heading `compass` (the episode frame, sim/episode_frame.h).
  void add_view(const std::vector<float>& depth, int width, int height,
                const std::vector<uint8_t>& labels, int labels_size, const Eigen::Vector2d& gps,
                double compass, const ViewGeometry& view = {});

  // One piece of evidence at a point of the episode frame: a free or occupied point, with
  // its evidence class (or -1 for none). Points of class kNoRoomEvidence are dropped.
  void add_point(const Eigen::Vector2d& point, bool occupied, int evidence);

  // The egocentric crop as kEvidenceChannels x cells x cells floats in [0, 1], laid out as
  // the ground-truth ego crops (agent at the centre heading up; sim/topdown.h).
  std::vector<float> ego_input(const Eigen::Vector2d& gps, double compass) const;

  // Whether a crop cell of ego_input has any evidence (the "observed region").
  static bool observed(const std::vector<float>& input, int cells, int row, int col) {
    return input[static_cast<size_t>(row) * cells + col] > 0;
  }

  int crop_cells() const { return crop_cells_; }
  double metres_per_cell() const { return cell_m_; }

 private:
  struct CellCounts {
    float free = 0, occupied = 0;
    std::array<float, kEvidenceClasses> evidence{};
  };
  int index_of_point(const Eigen::Vector2d& point) const;  // -1 off the grid

  int crop_cells_;
  double cell_m_;
  double half_extent_m_;
  int side_;
  std::vector<CellCounts> cells_;
};

}  // namespace unscene
