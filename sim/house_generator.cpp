#include "sim/house_generator.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "sim/furnishing.h"
#include "sim/label_grid.h"
#include "sim/random.h"

namespace unscene {
namespace {

constexpr double kCell = 0.5;  // layout grid, metres
constexpr int kFreeCell = -2;
constexpr int kPublicZone = 1000;
constexpr int kPrivateZone = 1001;
constexpr int kCandidates = 24;
constexpr int kMaxAttempts = 240;

enum class Zone { public_zone, private_zone };

struct RoomRequest {
  RoomType type;
  Zone zone;
  double area;  // target, m2
};

struct Program {
  std::vector<RoomRequest> rooms;
  bool open_plan = false;  // kitchen, dining and living joined by open walls
  bool hallway = false;
};

bool is_leaf(RoomType t) {
  return t == RoomType::bathroom || t == RoomType::closet || t == RoomType::toilet ||
         t == RoomType::laundry;
}

bool is_open_plan_type(RoomType t) {
  return t == RoomType::kitchen || t == RoomType::dining_room || t == RoomType::living_room;
}

// ---------------------------------------------------------------------------------------
// Stage 1: the room program.

Program sample_program(Rng& rng) {
  Program p;
  // Skewed towards small homes, with a tail of large ones.
  const double u = rng.uniform();
  const double scale = 0.9 + 0.8 * u * u;
  auto add = [&](RoomType t, Zone z, double lo, double hi) {
    p.rooms.push_back({t, z, scale * rng.uniform(lo, hi)});
  };
  const int bedrooms = 1 + static_cast<int>(rng.weighted({0.46, 0.31, 0.14, 0.09}));
  int bathrooms = 1;
  if (bedrooms >= 2 && rng.bernoulli(0.55)) ++bathrooms;
  if (bedrooms >= 3 && rng.bernoulli(0.35)) ++bathrooms;

  add(RoomType::living_room, Zone::public_zone, 18, 32);
  add(RoomType::kitchen, Zone::public_zone, 9, 16);
  const double dining = rng.uniform();
  if (dining < 0.45) {
    add(RoomType::dining_room, Zone::public_zone, 8, 13);
  } else if (dining < 0.75) {
    add(RoomType::dining_room, Zone::public_zone, 7, 11);
    p.open_plan = true;
  } else {
    p.open_plan = rng.bernoulli(0.3);
  }
  if (rng.bernoulli(0.4)) add(RoomType::entryway, Zone::public_zone, 3, 6);
  if (rng.bernoulli(0.2)) add(RoomType::toilet, Zone::public_zone, 1.5, 2.5);
  if (rng.bernoulli(0.3)) add(RoomType::laundry, Zone::public_zone, 3, 5);

  for (int i = 0; i < bedrooms; ++i)
    add(RoomType::bedroom, Zone::private_zone, i == 0 ? 10 : 7.5, i == 0 ? 15 : 11);
  for (int i = 0; i < bathrooms; ++i) add(RoomType::bathroom, Zone::private_zone, 3, 5.5);
  int closets = 0;
  for (int i = 0; i < bedrooms && closets < 2; ++i)
    if (rng.bernoulli(0.3)) ++closets;
  for (int i = 0; i < closets; ++i) add(RoomType::closet, Zone::private_zone, 1.5, 3);
  if (rng.bernoulli(0.25)) add(RoomType::office, Zone::private_zone, 7, 11);

  p.hallway = (bedrooms + bathrooms >= 3) ? rng.bernoulli(0.9) : rng.bernoulli(0.3);
  // The hallway's area comes from its strip; it still counts towards the 14-room cap.
  const size_t cap = p.hallway ? 13 : 14;
  while (p.rooms.size() > cap) {
    const auto optional = std::find_if(p.rooms.rbegin(), p.rooms.rend(), [](const RoomRequest& r) {
      return r.type == RoomType::closet || r.type == RoomType::office ||
             r.type == RoomType::laundry || r.type == RoomType::toilet;
    });
    p.rooms.erase(std::next(optional).base());
  }
  return p;
}

// ---------------------------------------------------------------------------------------
// Stage 2: the footprint on the layout grid.


constexpr std::array<std::array<int, 2>, 4> kSteps = {{{-1, 0}, {1, 0}, {0, -1}, {0, 1}}};

LabelGrid make_footprint(Rng& rng, double area, int room_count, std::string& shape) {
  const std::vector<double> weights = room_count <= 5 ? std::vector<double>{0.6, 0.3, 0.05, 0.05}
                                                      : std::vector<double>{0.3, 0.35, 0.15, 0.2};
  static const char* kShapes[] = {"rectangle", "L", "T", "U"};
  const size_t kind = rng.weighted(weights);
  shape = kShapes[kind];
  const double aspect = rng.uniform(1.0, 1.6);
  double fx = 0, fz = 0, keep = 1;
  if (kind == 1) {
    fx = rng.uniform(0.3, 0.5), fz = rng.uniform(0.3, 0.5), keep = 1 - fx * fz;
  } else if (kind == 2) {
    fx = rng.uniform(0.2, 0.3), fz = rng.uniform(0.35, 0.5), keep = 1 - 2 * fx * fz;
  } else if (kind == 3) {
    fx = rng.uniform(0.25, 0.38), fz = rng.uniform(0.3, 0.5), keep = 1 - fx * fz;
  }
  const double box = area / keep;
  LabelGrid g;
  g.cols = std::max(8, static_cast<int>(std::lround(std::sqrt(box * aspect) / kCell)));
  g.rows = std::max(8, static_cast<int>(std::lround(std::sqrt(box / aspect) / kCell)));
  g.labels.assign(g.rows * g.cols, kFreeCell);
  const int cut_c = std::max(1, static_cast<int>(std::lround(fx * g.cols)));
  const int cut_r = std::max(1, static_cast<int>(std::lround(fz * g.rows)));
  auto cut = [&](int r0, int r1, int c0, int c1) {
    for (int r = r0; r < r1; ++r)
      for (int c = c0; c < c1; ++c) g.ref(r, c) = kOutsideCell;
  };
  if (kind == 1) cut(0, cut_r, 0, cut_c);
  if (kind == 2) {
    cut(0, cut_r, 0, cut_c);
    cut(0, cut_r, g.cols - cut_c, g.cols);
  }
  if (kind == 3) {
    const int c0 = (g.cols - cut_c) / 2;
    cut(0, cut_r, c0, c0 + cut_c);
  }
  // Random orientation: transpose and/or mirror.
  LabelGrid out = g;
  const bool transpose = rng.bernoulli(0.5), flip_r = rng.bernoulli(0.5),
             flip_c = rng.bernoulli(0.5);
  if (transpose) std::swap(out.rows, out.cols);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      int rr = flip_r ? g.rows - 1 - r : r, cc = flip_c ? g.cols - 1 - c : c;
      if (transpose) std::swap(rr, cc);
      out.ref(rr, cc) = g.at(r, c);
    }
  return out;
}

// ---------------------------------------------------------------------------------------
// Stage 3: constrained growth.

struct Region {
  int label;
  double target_cells;
  int cells = 0;
  int r0 = 0, r1 = 0, c0 = 0, c1 = 0;  // bounding rows/cols, inclusive
};

void claim(LabelGrid& g, Region& region, int r, int c) {
  g.ref(r, c) = region.label;
  ++region.cells;
  region.r0 = std::min(region.r0, r), region.r1 = std::max(region.r1, r);
  region.c0 = std::min(region.c0, c), region.c1 = std::max(region.c1, c);
}

// Cells of `claimable` that would extend region's extreme row/col in direction `step`,
// restricted to the longest contiguous run. Rectangular growth requires the whole side.
std::vector<std::array<int, 2>> growth_run(const LabelGrid& g, const Region& region, int step,
                                           int claimable, bool whole_side) {
  const auto [dr, dc] = kSteps[step];
  std::vector<std::array<int, 2>> best, run;
  auto flush = [&] {
    if (run.size() > best.size()) best = run;
    run.clear();
  };
  if (dr != 0) {
    const int r = dr < 0 ? region.r0 : region.r1;
    for (int c = region.c0; c <= region.c1; ++c) {
      const bool owned = g.at(r, c) == region.label;
      if (owned && g.at(r + dr, c) == claimable) {
        run.push_back({r + dr, c});
      } else {
        if (whole_side) return {};
        flush();
      }
    }
  } else {
    const int c = dc < 0 ? region.c0 : region.c1;
    for (int r = region.r0; r <= region.r1; ++r) {
      const bool owned = g.at(r, c) == region.label;
      if (owned && g.at(r, c + dc) == claimable) {
        run.push_back({r, c + dc});
      } else {
        if (whole_side) return {};
        flush();
      }
    }
  }
  flush();
  return best;
}

// Grows regions (each already holding its seed cell) over cells labelled `claimable`.
// Returns false when some claimable cell could not be reached.
bool grow(LabelGrid& g, std::vector<Region>& regions, int claimable, Rng& rng,
          double max_aspect = 2.0) {
  // Rectangular growth, always feeding the region furthest below its target.
  for (bool whole_side : {true, false}) {
    std::vector<bool> active(regions.size(), true);
    while (true) {
      int pick = -1;
      double lowest = 1.0;
      for (size_t i = 0; i < regions.size(); ++i) {
        const double ratio = regions[i].cells / regions[i].target_cells;
        if (active[i] && ratio < lowest) lowest = ratio, pick = static_cast<int>(i);
      }
      if (pick < 0) break;
      Region& region = regions[pick];
      int best_step = -1;
      double best_score = std::numeric_limits<double>::infinity();
      std::vector<std::array<int, 2>> best_run;
      for (int step = 0; step < 4; ++step) {
        auto run = growth_run(g, region, step, claimable, whole_side);
        if (run.empty() || (!whole_side && run.size() < 2 && region.cells > 2)) continue;
        const int h = region.r1 - region.r0 + 1 + (kSteps[step][0] != 0);
        const int w = region.c1 - region.c0 + 1 + (kSteps[step][1] != 0);
        const double aspect = static_cast<double>(std::max(h, w)) / std::min(h, w);
        if (whole_side && aspect > max_aspect && region.cells > 4) continue;
        const double score = aspect - 0.01 * static_cast<double>(run.size()) + 0.05 * rng.uniform();
        if (score < best_score) best_score = score, best_step = step, best_run = std::move(run);
      }
      if (best_step < 0) {
        active[pick] = false;
        continue;
      }
      for (const auto& [r, c] : best_run) claim(g, region, r, c);
    }
  }
  // Fill: leftover cells go to the neighbouring region furthest below its target.
  bool changed = true;
  while (changed) {
    changed = false;
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) {
        if (g.at(r, c) != claimable) continue;
        int pick = -1;
        double lowest = std::numeric_limits<double>::infinity();
        for (const auto& [dr, dc] : kSteps)
          for (size_t i = 0; i < regions.size(); ++i)
            if (g.at(r + dr, c + dc) == regions[i].label) {
              const double ratio = regions[i].cells / regions[i].target_cells;
              if (ratio < lowest) lowest = ratio, pick = static_cast<int>(i);
            }
        if (pick >= 0) {
          claim(g, regions[pick], r, c);
          changed = true;
        }
      }
  }
  return std::none_of(g.labels.begin(), g.labels.end(), [&](int l) { return l == claimable; });
}

// Picks `count` seed cells among those labelled `claimable`, spread by farthest-point
// sampling from a random first cell.
std::vector<std::array<int, 2>> spread_seeds(const LabelGrid& g, int claimable, size_t count,
                                             Rng& rng) {
  std::vector<std::array<int, 2>> cells;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (g.at(r, c) == claimable) cells.push_back({r, c});
  std::vector<std::array<int, 2>> seeds;
  if (cells.size() < count) return seeds;
  seeds.push_back(cells[rng.next() % cells.size()]);
  while (seeds.size() < count) {
    double best = -1;
    std::array<int, 2> pick{};
    for (const auto& cell : cells) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& s : seeds)
        nearest = std::min(nearest, std::hypot(cell[0] - s[0], cell[1] - s[1]));
      // Jitter keeps candidates from always choosing the same corners.
      nearest *= rng.uniform(0.7, 1.0);
      if (nearest > best) best = nearest, pick = cell;
    }
    seeds.push_back(pick);
  }
  return seeds;
}

// A 2-cell-wide hallway strip in the private zone, starting next to the public zone.
// Returns the number of cells it took.
int grow_hallway(LabelGrid& g, int label, Rng& rng) {
  struct Start {
    int r, c, step;  // private cell and the step that leads to its public neighbour
  };
  std::vector<Start> starts;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      if (g.at(r, c) != kPrivateZone) continue;
      for (int s = 0; s < 4; ++s)
        if (g.at(r + kSteps[s][0], c + kSteps[s][1]) == kPublicZone) starts.push_back({r, c, s});
    }
  if (starts.empty()) return 0;
  const Start start = starts[rng.next() % starts.size()];
  const auto [pr, pc] = kSteps[start.step];
  // Either into the private zone (along = away from public) or along the zone boundary.
  const bool perpendicular = rng.bernoulli(0.6);
  std::array<int, 2> along =
      perpendicular ? std::array<int, 2>{-pr, -pc} : std::array<int, 2>{pc, pr};
  std::array<int, 2> across =
      perpendicular ? std::array<int, 2>{pc, pr} : std::array<int, 2>{-pr, -pc};
  if (perpendicular && rng.bernoulli(0.5)) across = {-across[0], -across[1]};
  const int max_length = rng.uniform_int(6, 20);
  auto free_section = [&](int r, int c) {
    return g.at(r, c) == kPrivateZone && g.at(r + across[0], c + across[1]) == kPrivateZone;
  };
  if (!free_section(start.r, start.c)) return 0;
  std::vector<std::array<int, 2>> spine = {{start.r, start.c}};
  for (int dir : {1, -1}) {
    int r = start.r, c = start.c;
    while (static_cast<int>(spine.size()) < max_length) {
      r += dir * along[0], c += dir * along[1];
      if (!free_section(r, c)) break;
      spine.push_back({r, c});
    }
  }
  if (spine.size() < 4) return 0;
  for (const auto& [r, c] : spine) {
    g.ref(r, c) = label;
    g.ref(r + across[0], c + across[1]) = label;
  }
  return static_cast<int>(2 * spine.size());
}

// ---------------------------------------------------------------------------------------
// Cells to polygons and walls.

// The counter-clockwise outline of a label's cells, or empty when they are not one simple
// polygon (disconnected, holed, or touching themselves at a corner).

// ---------------------------------------------------------------------------------------
// Stage 4: the door graph.

// How natural a doorway between two room types is: 0 never, 10 the usual one.
double door_affinity(RoomType a, RoomType b) {
  auto one_way = [](RoomType x, RoomType y) -> double {
    using T = RoomType;
    switch (x) {
      case T::bathroom:
        return y == T::hallway       ? 10
               : y == T::bedroom     ? 7
               : y == T::entryway    ? 4
               : y == T::living_room ? 3
               : y == T::office      ? 1
                                     : 0;
      case T::closet:
        return y == T::bedroom       ? 10
               : y == T::hallway     ? 7
               : y == T::entryway    ? 6
               : y == T::office      ? 3
               : y == T::living_room ? 2
                                     : 0;
      case T::toilet:
        return y == T::hallway       ? 10
               : y == T::entryway    ? 9
               : y == T::living_room ? 5
               : y == T::dining_room ? 2
                                     : 0;
      case T::laundry: return y == T::kitchen ? 10 : y == T::hallway ? 7 : y == T::entryway ? 5 : 0;
      case T::bedroom:
        return y == T::hallway       ? 10
               : y == T::living_room ? 6
               : y == T::entryway    ? 4
               : y == T::dining_room ? 2
               : y == T::office      ? 2
               : y == T::kitchen     ? 1
                                     : 0;
      case T::office:
        return y == T::hallway       ? 8
               : y == T::living_room ? 7
               : y == T::entryway    ? 6
               : y == T::dining_room ? 3
               : y == T::bedroom     ? 3
               : y == T::kitchen     ? 1
                                     : 0;
      case T::hallway:
        return y == T::living_room || y == T::entryway ? 10
               : y == T::dining_room                   ? 6
               : y == T::hallway                       ? 5
               : y == T::kitchen                       ? 4
                                                       : 0;
      case T::kitchen:
        return y == T::dining_room   ? 10
               : y == T::living_room ? 8
               : y == T::entryway    ? 5
               : y == T::hallway     ? 5
                                     : 0;
      case T::dining_room:
        return y == T::kitchen || y == T::living_room ? 10
               : y == T::entryway                     ? 5
               : y == T::hallway                      ? 5
                                                      : 0;
      case T::living_room:
        return y == T::entryway || y == T::hallway || y == T::dining_room ? 10
               : y == T::kitchen                                          ? 8
                                                                          : 0;
      case T::entryway:
        return y == T::living_room   ? 10
               : y == T::hallway     ? 8
               : y == T::dining_room ? 6
               : y == T::kitchen     ? 5
                                     : 0;
    }
    return 0;
  };
  if (is_leaf(a) && is_leaf(b)) return 0;
  if (is_leaf(a)) return one_way(a, b);
  if (is_leaf(b)) return one_way(b, a);
  return std::max(one_way(a, b), one_way(b, a));
}

struct Layout {
  std::vector<RoomType> types;
  std::vector<double> target_area;
  std::vector<Polygon> polygons;
  std::vector<BoundarySegment> segments;
  std::vector<std::pair<int, int>> door_pairs;  // through a doorway
  std::set<std::pair<int, int>> open_pairs;     // joined by open walls
  int entrance_room = -1;
  Polygon footprint;
  std::string shape;
  double score = 0;
};

double shared_length(const Layout& layout, int a, int b) {
  double best = 0;
  for (const BoundarySegment& s : layout.segments)
    if (s.room_a == std::min(a, b) && s.room_b == std::max(a, b))
      best = std::max(best, (s.b - s.a).norm());
  return best;
}

// Connects the rooms; returns false when the layout cannot be made into a sensible house.
bool connect_rooms(Layout& layout, bool open_plan, Rng& rng, double& penalty) {
  const int n = static_cast<int>(layout.types.size());
  constexpr double kMinDoorWall = 1.5;
  std::vector<std::vector<double>> weight(n, std::vector<double>(n, 0));
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const double length = shared_length(layout, a, b);
      const bool open = open_plan && is_open_plan_type(layout.types[a]) &&
                        is_open_plan_type(layout.types[b]) && length >= 1.0;
      if (open) {
        layout.open_pairs.insert({a, b});
        weight[a][b] = weight[b][a] = 100;
      } else if (length >= kMinDoorWall) {
        weight[a][b] = weight[b][a] = door_affinity(layout.types[a], layout.types[b]);
      }
    }
  // The entrance: an entryway, else the living room, else any public room, on the outside.
  double best_outside = 0;
  for (int pass = 0; pass < 3 && layout.entrance_room < 0; ++pass)
    for (int i = 0; i < n; ++i) {
      const RoomType t = layout.types[i];
      const bool wanted = pass == 0   ? t == RoomType::entryway
                          : pass == 1 ? t == RoomType::living_room
                                      : (is_open_plan_type(t) || t == RoomType::hallway);
      if (!wanted) continue;
      for (const BoundarySegment& s : layout.segments)
        if (s.room_a == i && s.room_b == kOutside && (s.b - s.a).norm() >= 1.5 &&
            (s.b - s.a).norm() > best_outside)
          best_outside = (s.b - s.a).norm(), layout.entrance_room = i;
    }
  if (layout.entrance_room < 0) return false;
  if (is_leaf(layout.types[layout.entrance_room])) return false;

  // Maximum spanning tree (Prim) over the rooms that carry traffic.
  std::vector<bool> in_tree(n, false);
  in_tree[layout.entrance_room] = true;
  int carriers = 0;
  for (int i = 0; i < n; ++i) carriers += !is_leaf(layout.types[i]);
  for (int added = 1; added < carriers; ++added) {
    int best_a = -1, best_b = -1;
    double best = 0;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        if (in_tree[a] && !in_tree[b] && !is_leaf(layout.types[b]) && weight[a][b] > best)
          best = weight[a][b], best_a = a, best_b = b;
    if (best_a < 0) return false;
    in_tree[best_b] = true;
    if (best < 100) {
      layout.door_pairs.push_back({best_a, best_b});
      penalty += (10 - best) / 10;
    }
  }
  // Leaves hang on their most natural non-leaf neighbour.
  for (int leaf = 0; leaf < n; ++leaf) {
    if (!is_leaf(layout.types[leaf])) continue;
    std::vector<std::pair<double, int>> options;
    for (int other = 0; other < n; ++other)
      if (!is_leaf(layout.types[other]) && weight[leaf][other] > 0)
        options.push_back({weight[leaf][other], other});
    if (options.empty()) return false;
    std::sort(options.rbegin(), options.rend());
    layout.door_pairs.push_back({options[0].second, leaf});
    penalty += (10 - options[0].first) / 10;
    // A few bathrooms open both to a bedroom and to the hallway.
    if (layout.types[leaf] == RoomType::bathroom && options.size() > 1 && options[1].first >= 7 &&
        rng.bernoulli(0.35))
      layout.door_pairs.push_back({options[1].second, leaf});
  }
  // Extra loops through the public rooms.
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      if (weight[a][b] < 8 || weight[a][b] >= 100) continue;
      if (is_leaf(layout.types[a]) || is_leaf(layout.types[b])) continue;
      if (layout.types[a] == RoomType::bedroom || layout.types[b] == RoomType::bedroom) continue;
      const bool present =
          std::any_of(layout.door_pairs.begin(), layout.door_pairs.end(), [&](auto p) {
            return (p.first == a && p.second == b) || (p.first == b && p.second == a);
          });
      if (!present && rng.bernoulli(0.5)) layout.door_pairs.push_back({a, b});
    }
  return true;
}

// How far a layout is from its program and from real homes; lower is better.
double layout_penalty(const Layout& layout) {
  double penalty = 0;
  const int n = static_cast<int>(layout.types.size());
  for (int i = 0; i < n; ++i) {
    const RoomType t = layout.types[i];
    const Rect box = bounding_rect(layout.polygons[i]);
    const double area = signed_area(layout.polygons[i]);
    if (t != RoomType::hallway)
      penalty += 2.0 * std::abs(area - layout.target_area[i]) / layout.target_area[i];
    const double short_side = std::min(box.width(), box.depth());
    const double aspect = std::max(box.width(), box.depth()) / short_side;
    if (t != RoomType::hallway && aspect > 2.2) penalty += 0.5 * (aspect - 2.2);
    const double min_side =
        (t == RoomType::closet || t == RoomType::toilet)                                 ? 1.0
        : (t == RoomType::bathroom || t == RoomType::laundry || t == RoomType::entryway) ? 1.5
                                                                                         : 2.5;
    if (t != RoomType::hallway && short_side < min_side) penalty += 3 * (min_side - short_side);
    penalty += 0.15 * (static_cast<double>(layout.polygons[i].size()) - 4);
    penalty += 0.5 * (1 - area / box.area());  // ragged outlines
  }
  // Kitchens sit next to the dining room when there is one.
  for (int k = 0; k < n; ++k)
    if (layout.types[k] == RoomType::kitchen)
      for (int d = 0; d < n; ++d)
        if (layout.types[d] == RoomType::dining_room && shared_length(layout, k, d) < 1.5)
          penalty += 2;
  return penalty;
}

std::optional<Layout> try_layout(const Program& program, Rng& rng) {
  double total = 0;
  for (const RoomRequest& r : program.rooms) total += r.area;
  const double hallway_area = program.hallway ? 0.08 * total : 0;
  Layout layout;
  LabelGrid g = make_footprint(rng, total + hallway_area, static_cast<int>(program.rooms.size()),
                               layout.shape);
  const Vec2 origin(-kCell * (g.cols / 2), -kCell * (g.rows / 2));

  // Zones.
  double public_area = 0;
  for (const RoomRequest& r : program.rooms)
    if (r.zone == Zone::public_zone) public_area += r.area;
  const double cell_area = kCell * kCell;
  int inside = 0;
  for (int l : g.labels) inside += (l == kFreeCell);
  const double public_share = public_area / (total + hallway_area);
  std::vector<Region> zones = {{kPublicZone, public_share * inside},
                               {kPrivateZone, (1 - public_share) * inside}};
  {
    const auto seeds = spread_seeds(g, kFreeCell, 2, rng);
    if (seeds.size() < 2) return std::nullopt;
    for (size_t i = 0; i < 2; ++i) {
      zones[i].r0 = zones[i].r1 = seeds[i][0];
      zones[i].c0 = zones[i].c1 = seeds[i][1];
      claim(g, zones[i], seeds[i][0], seeds[i][1]);
    }
    if (!grow(g, zones, kFreeCell, rng, 3.0)) return std::nullopt;
  }

  // Rooms: hallway first, then every zone's rooms.
  for (const RoomRequest& r : program.rooms) {
    layout.types.push_back(r.type);
    layout.target_area.push_back(r.area);
  }
  if (program.hallway) {
    const int label = static_cast<int>(layout.types.size());
    const int cells = grow_hallway(g, label, rng);
    if (cells > 0) {
      layout.types.push_back(RoomType::hallway);
      layout.target_area.push_back(cells * cell_area);
    }
  }
  for (Zone zone : {Zone::public_zone, Zone::private_zone}) {
    const int zone_label = zone == Zone::public_zone ? kPublicZone : kPrivateZone;
    std::vector<int> members;
    for (size_t i = 0; i < program.rooms.size(); ++i)
      if (program.rooms[i].zone == zone) members.push_back(static_cast<int>(i));
    int zone_cells = 0;
    for (int l : g.labels) zone_cells += (l == zone_label);
    double zone_target = 0;
    for (int m : members) zone_target += program.rooms[m].area;
    rng.shuffle(members);
    const auto seeds = spread_seeds(g, zone_label, members.size(), rng);
    if (seeds.size() != members.size()) return std::nullopt;
    std::vector<Region> regions;
    for (size_t i = 0; i < members.size(); ++i) {
      Region region{members[i],
                    std::max(1.0, program.rooms[members[i]].area / zone_target * zone_cells)};
      region.r0 = region.r1 = seeds[i][0];
      region.c0 = region.c1 = seeds[i][1];
      regions.push_back(region);
      claim(g, regions.back(), seeds[i][0], seeds[i][1]);
    }
    if (!grow(g, regions, zone_label, rng)) return std::nullopt;
  }

  // Outlines; every room must be one simple polygon.
  const int n = static_cast<int>(layout.types.size());
  for (int i = 0; i < n; ++i) {
    Polygon outline = trace_outline(g, i, origin, kCell);
    if (outline.size() < 4) return std::nullopt;
    layout.polygons.push_back(std::move(outline));
  }
  {
    LabelGrid house = g;
    for (int& l : house.labels) l = l >= 0 ? 0 : kOutsideCell;
    layout.footprint = trace_outline(house, 0, origin, kCell);
    if (layout.footprint.empty()) return std::nullopt;
  }
  layout.segments = boundary_segments(g, origin, kCell);
  double connection_penalty = 0;
  if (!connect_rooms(layout, program.open_plan, rng, connection_penalty)) return std::nullopt;
  layout.score = layout_penalty(layout) + 2 * connection_penalty;
  // An entryway belongs at the front door.
  for (size_t i = 0; i < layout.types.size(); ++i)
    if (layout.types[i] == RoomType::entryway && static_cast<int>(i) != layout.entrance_room)
      layout.score += 3;
  return layout;
}

// ---------------------------------------------------------------------------------------
// Stage 4 continued: walls, openings.

void build_walls_and_openings(const Layout& layout, HousePlan& plan, Rng& rng) {
  const double interior = rng.uniform(0.10, 0.15);
  constexpr double kExterior = 0.2;
  for (const BoundarySegment& s : layout.segments) {
    Wall w;
    w.a = s.a, w.b = s.b, w.room_a = s.room_a, w.room_b = s.room_b;
    w.thickness = s.room_b == kOutside ? kExterior : interior;
    w.open = s.room_b != kOutside && layout.open_pairs.count({s.room_a, s.room_b}) > 0;
    plan.walls.push_back(w);
  }
  auto longest_wall = [&](int a, int b) {
    int best = -1;
    for (size_t i = 0; i < plan.walls.size(); ++i) {
      const Wall& w = plan.walls[i];
      if (w.room_a == a && w.room_b == b && !w.open &&
          (best < 0 || w.length() > plan.walls[best].length()))
        best = static_cast<int>(i);
    }
    return best;
  };
  auto place_door = [&](int wall, double width) {
    const Wall& w = plan.walls[wall];
    const double clearance = 0.25;
    const double slack = w.length() - width - 2 * clearance;
    assert(slack >= -1e-9);
    // Doors sit near a corner more often than in the middle, as in real homes.
    const double u = rng.bernoulli(0.6) ? rng.uniform(0, 0.2) : rng.uniform(0, 1);
    const double t =
        clearance + width / 2 + (rng.bernoulli(0.5) ? u : 1 - u) * std::max(0.0, slack);
    const Vec2 dir = (w.b - w.a) / w.length();
    plan.doors.push_back({wall, w.a + t * dir, width, 2.1});
  };
  {
    const int exterior = longest_wall(layout.entrance_room, kOutside);
    assert(exterior >= 0);
    place_door(exterior, std::min(rng.uniform(1.0, 1.2), plan.walls[exterior].length() - 0.5));
  }
  for (const auto& [p, q] : layout.door_pairs) {
    const int wall = longest_wall(std::min(p, q), std::max(p, q));
    assert(wall >= 0);
    place_door(wall, std::min(rng.uniform(0.8, 1.0), plan.walls[wall].length() - 0.5));
  }
  // Windows on exterior walls, spread evenly and clear of the entrance door.
  for (size_t i = 0; i < plan.walls.size(); ++i) {
    const Wall& w = plan.walls[i];
    if (!w.exterior() || w.length() < 1.5) continue;
    const RoomType t = plan.rooms[w.room_a].type;
    if (t == RoomType::closet || (t == RoomType::hallway && rng.bernoulli(0.5))) continue;
    const bool has_door = std::any_of(plan.doors.begin(), plan.doors.end(),
                                      [&](const Door& d) { return d.wall == static_cast<int>(i); });
    if (has_door) continue;
    const int count = std::clamp(static_cast<int>(w.length() / 3.0), 1, 3);
    const double width = std::min(rng.uniform(0.8, 1.6), w.length() / count - 0.7);
    if (width < 0.6) continue;
    const bool wet = t == RoomType::bathroom || t == RoomType::toilet;
    const double sill = wet ? 1.4 : t == RoomType::kitchen ? 1.05 : 0.9;
    const double height = wet ? 0.6 : std::min(1.3, 2.2 - sill);
    const Vec2 dir = (w.b - w.a) / w.length();
    for (int k = 0; k < count; ++k) {
      const double t_along = w.length() * (k + 0.5) / count;
      plan.windows.push_back({static_cast<int>(i), w.a + t_along * dir, width, sill, height});
    }
  }
}

}  // namespace

uint64_t house_seed(Split split, uint64_t seed, int index) {
  const uint64_t stream = mix64(mix64(seed) ^ (0x5EEDull + static_cast<uint64_t>(index)));
  return (static_cast<uint64_t>(split) << 62) | (stream >> 2);
}

std::string house_id(Split split, uint64_t seed, int index) {
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "%04d", index);
  return std::string(name_of(split)) + "-" + std::to_string(seed) + "-" + suffix;
}

HousePlan generate_house(Split split, uint64_t seed, int index) {
  return generate_house_from_seed(house_seed(split, seed, index), split,
                                  house_id(split, seed, index));
}

HousePlan generate_house_from_seed(uint64_t seed, Split split, const std::string& id) {
  Rng rng(seed);
  Program program = sample_program(rng);
  std::optional<Layout> best;
  int valid = 0;
  for (int attempt = 0; valid < kCandidates && (attempt < kMaxAttempts || !best); ++attempt) {
    // An unlucky program (too many rooms for any layout tried so far) loses its extras.
    if (attempt > 0 && attempt % 80 == 0 && !best && program.rooms.size() > 4)
      program.rooms.pop_back();
    Rng candidate_rng(mix64(seed ^ (0xC0FFEEull + attempt)));
    auto layout = try_layout(program, candidate_rng);
    if (!layout) continue;
    ++valid;
    if (!best || layout->score < best->score) best = std::move(layout);
  }

  HousePlan plan;
  plan.id = id;
  plan.split = split;
  plan.seed = seed;
  plan.shape = best->shape;
  plan.wall_height = rng.uniform(2.5, 2.8);
  plan.footprint = best->footprint;
  for (size_t i = 0; i < best->types.size(); ++i) {
    Room room;
    room.type = best->types[i];
    room.polygon = best->polygons[i];
    plan.rooms.push_back(room);
  }
  build_walls_and_openings(*best, plan, rng);
  furnish(plan, rng);
  return plan;
}

}  // namespace unscene
