// The navigation mesh of a scene: built with Recast from the scene's triangles using
// Habitat's settings, queried through Detour. Only floor triangles are walkable; furniture
// and wall tops are obstacles (in Habitat they would be unreachable islands, which our
// generator never needs). Points on the navmesh lie about 1 cm above the floor.
// Every query is thread-safe: each call borrows a Detour query
// object from a small pool.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/geometry.h"
#include "sim/random.h"
#include "sim/scene.h"

namespace unscene {

// Habitat's NavMeshSettings defaults (docs/architecture.md, FACTS).
struct NavMeshSettings {
  double cell_size = 0.05;
  double cell_height = 0.2;
  double agent_height = 1.5;
  double agent_radius = 0.1;
  double agent_max_climb = 0.2;
  double agent_max_slope_deg = 45;
  int region_min_size = 20;
  int region_merge_size = 20;
  double edge_max_len = 12;
  double edge_max_error = 1.3;
  int verts_per_poly = 6;
  double detail_sample_dist = 6;
  double detail_sample_max_error = 1;
  bool filter_low_hanging_obstacles = true;
  bool filter_ledge_spans = true;
  bool filter_walkable_low_height_spans = true;
};

constexpr double kUnreachable = std::numeric_limits<double>::infinity();

// A query's inputs and outputs together: the straightened path between the snapped ends.
struct ShortestPath {
  Vec3 requested_start = Vec3::Zero();
  Vec3 requested_end = Vec3::Zero();
  std::vector<Vec3> points;  // from the snapped start to the snapped end; empty if unreachable
  double geodesic_distance = kUnreachable;
};

// A Detour navmesh as raw data: dtNavMeshParams and each tile's reference and bytes (standard
// Detour tile data). sim/habitat_navmesh.h reads and writes it as Habitat's .navmesh files.
struct DetourTiles {
  std::array<float, 3> origin{};
  float tile_width = 0;
  float tile_height = 0;
  int max_tiles = 0;
  int max_polys = 0;
  struct Tile {
    uint32_t ref = 0;
    std::vector<unsigned char> data;
  };
  std::vector<Tile> tiles;
};

struct StepResult {
  Vec3 position;  // where the agent ends up, after sliding along walls
  bool collided = false;
};

class NavMesh {
 public:
  // Throws Error when Recast or Detour fail (the scene has no walkable floor, ...).
  static NavMesh build(const Scene& scene, const NavMeshSettings& settings = {});
  // A navmesh from Detour data (a loaded .navmesh file). It must hold exactly one tile, as
  // habitat-sim builds them; throws Error naming `source` when Detour refuses the data.
  static NavMesh from_detour_tiles(const DetourTiles& tiles, const std::string& source);

  // This navmesh's Detour data, for saving.
  DetourTiles detour_tiles() const;

  // Keeps only the polygons whose every vertex lies at a height in [y_min, y_max], as one
  // floor of a scan whose navmesh joins its floors by stairs; the others are left out of
  // every query, of the islands and of triangles().
  void keep_heights(double y_min, double y_max);

  NavMesh(NavMesh&&) noexcept;
  NavMesh& operator=(NavMesh&&) noexcept;
  ~NavMesh();

  // The nearest navigable point within Habitat's search box (2, 4, 2) m, or nullopt.
  std::optional<Vec3> snap(const Vec3& p) const;
  // On the navmesh: the nearest navigable point lies within `tolerance` m horizontally
  // and 0.5 m vertically.
  bool is_navigable(const Vec3& p, double tolerance = 0.05) const;

  int island_count() const;
  // The island (connected component of the polygon graph) of the nearest polygon, or -1.
  int island_of(const Vec3& p) const;
  // Largest distance from the island's centroid to one of its vertices.
  double island_radius(int island) const;
  double island_area(int island) const;

  // A uniformly distributed navigable point (by area), on `island` or on any island (-1).
  Vec3 random_point(Rng& rng, int island = -1) const;

  ShortestPath shortest_path(const Vec3& start, const Vec3& end) const;
  double geodesic_distance(const Vec3& start, const Vec3& end) const {
    return shortest_path(start, end).geodesic_distance;
  }

  // Moves from `from` towards `to` along the surface, sliding along walls (Detour
  // moveAlongSurface, then the height from the polygon). Collided as Habitat defines it.
  StepResult try_step(const Vec3& from, const Vec3& to) const;

  // Distance from p to the nearest navmesh boundary (wall or obstacle), up to max_search.
  double distance_to_obstacle(const Vec3& p, double max_search = 2.0) const;

  // The walkable surface as triangles (convex polygons fanned), for maps and fields.
  std::vector<std::array<Vec3, 3>> triangles() const;
  int polygon_count() const;

 private:
  struct Impl;
  explicit NavMesh(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace unscene
