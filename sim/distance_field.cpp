#include "sim/distance_field.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <set>

namespace unscene {
namespace {

struct Move {
  int dr, dc;
  float length;                          // in cells
  std::vector<std::pair<int, int>> via;  // cells the straight segment passes through
};

// The 32 moves (1,0), (1,1), (2,1), (3,1), (3,2) and their reflections, with the cells each
// one crosses (sampled densely along the segment between the two cell centres).
const std::vector<Move>& moves() {
  static const std::vector<Move> all = [] {
    std::vector<Move> out;
    std::set<std::pair<int, int>> seen;
    const int base[][2] = {{1, 0}, {1, 1}, {2, 1}, {3, 1}, {3, 2}};
    for (const auto& b : base)
      for (int swap = 0; swap < 2; ++swap)
        for (int sr : {-1, 1})
          for (int sc : {-1, 1}) {
            const int dr = sr * (swap ? b[1] : b[0]), dc = sc * (swap ? b[0] : b[1]);
            if (!seen.insert({dr, dc}).second) continue;
            Move m{dr, dc, static_cast<float>(std::hypot(dr, dc)), {}};
            std::set<std::pair<int, int>> cells;
            for (int k = 1; k < 64; ++k) {
              const double t = k / 64.0;
              // Cell centres sit at integer coordinates; a cell spans +-0.5 around them.
              const double r = t * dr, c = t * dc;
              cells.insert(
                  {static_cast<int>(std::floor(r + 0.5)), static_cast<int>(std::floor(c + 0.5))});
            }
            cells.erase({0, 0});
            cells.erase({dr, dc});
            m.via.assign(cells.begin(), cells.end());
            out.push_back(m);
          }
    return out;
  }();
  return all;
}

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace

NavigableGrid NavigableGrid::from_navmesh(const NavMesh& navmesh, double metres_per_cell) {
  const auto triangles = navmesh.triangles();
  NavigableGrid out;
  if (triangles.empty()) return out;
  Rect bounds{{triangles[0][0].x(), triangles[0][0].z()},
              {triangles[0][0].x(), triangles[0][0].z()}};
  double height = 0;
  for (const auto& t : triangles)
    for (const Vec3& v : t) {
      bounds.min = bounds.min.cwiseMin(Vec2(v.x(), v.z()));
      bounds.max = bounds.max.cwiseMax(Vec2(v.x(), v.z()));
      height += v.y();
    }
  out.height_ = static_cast<float>(height / (3.0 * static_cast<double>(triangles.size())));
  out.grid_ = MapGrid::covering(bounds, metres_per_cell, metres_per_cell);
  out.navigable_.assign(out.grid_.size(), 0);
  // A cell is navigable when its centre lies on, or within half a cell of, a navmesh
  // triangle: narrow passages of the navmesh then stay connected on the grid.
  const double reach = 0.5 * metres_per_cell;
  for (const auto& t : triangles) {
    const Vec2 a(t[0].x(), t[0].z()), b(t[1].x(), t[1].z()), c(t[2].x(), t[2].z());
    const Cell lo = out.grid_.world_to_cell(a.cwiseMin(b).cwiseMin(c) - Vec2(reach, reach));
    const Cell hi = out.grid_.world_to_cell(a.cwiseMax(b).cwiseMax(c) + Vec2(reach, reach));
    const double orientation = cross2(b - a, c - a) >= 0 ? 1 : -1;
    for (int r = std::max(0, lo.row); r <= std::min(out.grid_.rows - 1, hi.row); ++r)
      for (int col = std::max(0, lo.col); col <= std::min(out.grid_.cols - 1, hi.col); ++col) {
        uint8_t& cell = out.navigable_[out.grid_.index({r, col})];
        if (cell) continue;
        const Vec2 p = out.grid_.cell_to_world({r, col});
        const bool inside = orientation * cross2(b - a, p - a) >= 0 &&
                            orientation * cross2(c - b, p - b) >= 0 &&
                            orientation * cross2(a - c, p - c) >= 0;
        if (inside || distance_to_segment(p, a, b) <= reach ||
            distance_to_segment(p, b, c) <= reach || distance_to_segment(p, c, a) <= reach)
          cell = 1;
      }
  }
  return out;
}

int NavigableGrid::nearest_navigable(const Vec3& p, int search) const {
  const Cell cell = grid_.world_to_cell(p.x(), p.z());
  if (navigable(cell)) return grid_.index(cell);
  int best = -1;
  double best_distance = std::numeric_limits<double>::infinity();
  for (int dr = -search; dr <= search; ++dr)
    for (int dc = -search; dc <= search; ++dc) {
      const Cell c{cell.row + dr, cell.col + dc};
      if (!navigable(c)) continue;
      const double d = (grid_.cell_to_world(c) - Vec2(p.x(), p.z())).norm();
      if (d < best_distance) best_distance = d, best = grid_.index(c);
    }
  return best;
}

std::vector<float> DistanceField::search(const NavigableGrid& g,
                                         std::vector<std::pair<int, float>> sources) {
  const MapGrid& grid = g.grid();
  const float metres = static_cast<float>(grid.metres_per_cell);
  std::vector<float> distance(grid.size(), std::numeric_limits<float>::infinity());
  using Entry = std::pair<float, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  for (const auto& [index, d] : sources)
    if (index >= 0 && d < distance[index]) {
      distance[index] = d;
      queue.push({d, index});
    }
  const auto& all_moves = moves();
  while (!queue.empty()) {
    const auto [d, index] = queue.top();
    queue.pop();
    if (d > distance[index]) continue;
    const int row = index / grid.cols, col = index % grid.cols;
    for (const Move& m : all_moves) {
      const Cell next{row + m.dr, col + m.dc};
      if (!g.navigable(next)) continue;
      const float nd = d + m.length * metres;
      const int ni = grid.index(next);
      if (nd >= distance[ni]) continue;
      bool clear = true;
      for (const auto& [vr, vc] : m.via)
        if (!g.navigable(Cell{row + vr, col + vc})) {
          clear = false;
          break;
        }
      if (!clear) continue;
      distance[ni] = nd;
      queue.push({nd, ni});
    }
  }
  return distance;
}

DistanceField DistanceField::from_point(const NavigableGrid& grid, const Vec3& p) {
  // Seed the cells around p with their exact distance to it, so the field carries no
  // offset from rounding p to a cell centre.
  const MapGrid& g = grid.grid();
  const Vec2 xz(p.x(), p.z());
  std::vector<std::pair<int, float>> sources;
  const Cell centre = g.world_to_cell(xz);
  for (int dr = -1; dr <= 1; ++dr)
    for (int dc = -1; dc <= 1; ++dc) {
      const Cell c{centre.row + dr, centre.col + dc};
      if (grid.navigable(c))
        sources.push_back({g.index(c), static_cast<float>((g.cell_to_world(c) - xz).norm())});
    }
  if (sources.empty()) {
    const int nearest = grid.nearest_navigable(p);
    if (nearest >= 0)
      sources.push_back(
          {nearest, static_cast<float>(
                        (g.cell_to_world({nearest / g.cols, nearest % g.cols}) - xz).norm())});
  }
  return DistanceField(grid, search(grid, std::move(sources)));
}

DistanceField DistanceField::from_cells(const NavigableGrid& grid, const std::vector<int>& cells) {
  std::vector<std::pair<int, float>> sources;
  for (int c : cells) sources.push_back({c, 0.0f});
  return DistanceField(grid, search(grid, std::move(sources)));
}

double DistanceField::at(const Vec3& p) const {
  // The best of the neighbouring cells plus the straight last leg to p.
  const MapGrid& g = grid_->grid();
  const Vec2 xz(p.x(), p.z());
  const Cell centre = g.world_to_cell(xz);
  double best = std::numeric_limits<double>::infinity();
  for (int dr = -1; dr <= 1; ++dr)
    for (int dc = -1; dc <= 1; ++dc) {
      const Cell c{centre.row + dr, centre.col + dc};
      if (grid_->navigable(c))
        best = std::min(best, distance_[g.index(c)] + (g.cell_to_world(c) - xz).norm());
    }
  if (best < std::numeric_limits<double>::infinity()) return best;
  const int index = grid_->nearest_navigable(p);
  if (index < 0) return best;
  return distance_[index] + (g.cell_to_world({index / g.cols, index % g.cols}) - xz).norm();
}

}  // namespace unscene
