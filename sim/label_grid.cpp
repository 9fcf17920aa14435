#include "sim/label_grid.h"

#include <algorithm>
#include <map>
#include <utility>

#include "sim/house_plan.h"

namespace unscene {

Polygon trace_outline(const LabelGrid& g, int label, const Vec2& origin, double cell) {
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> next;  // (x, z) corners
  size_t edges = 0;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      if (g.at(r, c) != label) continue;
      auto add = [&](int x0, int z0, int x1, int z1) {
        next[{x0, z0}].push_back({x1, z1});
        ++edges;
      };
      if (g.at(r - 1, c) != label) add(c, r, c + 1, r);
      if (g.at(r, c + 1) != label) add(c + 1, r, c + 1, r + 1);
      if (g.at(r + 1, c) != label) add(c + 1, r + 1, c, r + 1);
      if (g.at(r, c - 1) != label) add(c, r + 1, c, r);
    }
  if (edges == 0) return {};
  for (const auto& [corner, outs] : next)
    if (outs.size() != 1) return {};
  Polygon loop;
  auto corner = next.begin()->first;
  for (size_t i = 0; i < edges; ++i) {
    loop.push_back(origin + cell * Vec2(corner.first, corner.second));
    corner = next[corner][0];
    if (corner == next.begin()->first) {
      if (i + 1 != edges) return {};  // more than one loop: a hole or a second piece
      break;
    }
  }
  return remove_collinear(loop);
}

std::vector<BoundarySegment> boundary_segments(const LabelGrid& g, const Vec2& origin,
                                               double cell) {
  std::vector<BoundarySegment> out;
  auto pair_of = [](int p, int q) {
    if (p < 0) return std::make_pair(q, kOutside);
    if (q < 0) return std::make_pair(p, kOutside);
    return std::make_pair(std::min(p, q), std::max(p, q));
  };
  auto sweep = [&](bool horizontal) {
    const int lines = horizontal ? g.rows : g.cols;
    const int length = horizontal ? g.cols : g.rows;
    for (int line = 0; line <= lines; ++line) {
      int run_start = -1;
      std::pair<int, int> run_pair{-9, -9};
      for (int t = 0; t <= length; ++t) {
        std::pair<int, int> pair{-9, -9};
        if (t < length) {
          const int p = horizontal ? g.at(line - 1, t) : g.at(t, line - 1);
          const int q = horizontal ? g.at(line, t) : g.at(t, line);
          if (p != q && (p >= 0 || q >= 0)) pair = pair_of(p, q);
        }
        if (pair != run_pair) {
          if (run_start >= 0) {
            const Vec2 a = horizontal ? Vec2(run_start, line) : Vec2(line, run_start);
            const Vec2 b = horizontal ? Vec2(t, line) : Vec2(line, t);
            out.push_back({origin + cell * a, origin + cell * b, run_pair.first, run_pair.second});
          }
          run_start = pair.first == -9 ? -1 : t;
          run_pair = pair;
        }
      }
    }
  };
  sweep(true);
  sweep(false);
  return out;
}

}  // namespace unscene
