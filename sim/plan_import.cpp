#include "sim/plan_import.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <sstream>

#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/furnishing.h"
#include "sim/house.h"
#include "sim/label_grid.h"
#include "sim/random.h"

namespace unscene {
namespace {

constexpr double kTypicalDoorWidth = 0.85;           // metres: the plans' doors, their README says
constexpr double kLargestEntryway = 6;               // m2
constexpr double kSmallestUnlabelledLivingRoom = 8;  // m2

struct Line {
  Vec2 a, b;  // metres, (x, z): the image's x and y (y grows downwards, as z does)
  std::string category;
};

// The lines in pixels; `import_r2v_plan` scales them.
std::vector<Line> parse_lines(const std::string& text, const std::string& source) {
  std::vector<Line> lines;
  std::istringstream in(text);
  std::string row;
  int number = 0;
  while (std::getline(in, row)) {
    ++number;
    if (row.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream fields(row);
    double x1, y1, x2, y2;
    Line line;
    if (!(fields >> x1 >> y1 >> x2 >> y2 >> line.category))
      throw Error(source + ":" + std::to_string(number) +
                  ": expected 'x1 y1 x2 y2 category', tab-separated");
    for (double v : {x1, y1, x2, y2})
      if (!std::isfinite(v) || std::abs(v) > 1e5)
        throw Error(source + ":" + std::to_string(number) + ": a coordinate out of range");
    line.a = Vec2(x1, y1);
    line.b = Vec2(x2, y2);
    lines.push_back(std::move(line));
  }
  return lines;
}

// The segmentation grid: barrier cells (walls and doors) and, later, labels.
struct Grid {
  Vec2 origin;
  double cell = 0.05;
  int rows = 0, cols = 0;
  std::vector<uint8_t> barrier;

  int index(int r, int c) const { return r * cols + c; }
  bool in(int r, int c) const { return r >= 0 && r < rows && c >= 0 && c < cols; }
  Vec2 centre(int r, int c) const { return origin + cell * Vec2(c + 0.5, r + 0.5); }
  std::pair<int, int> cell_of(const Vec2& p) const {
    return {static_cast<int>(std::floor((p.y() - origin.y()) / cell)),
            static_cast<int>(std::floor((p.x() - origin.x()) / cell))};
  }
};

// Marks the cells within `half` of the segment ab, extended by `extend` at both ends.
void draw_barrier(Grid& g, Vec2 a, Vec2 b, double half, double extend) {
  const double length = (b - a).norm();
  if (length < 1e-9) return;
  const Vec2 dir = (b - a) / length;
  a -= extend * dir;
  b += extend * dir;
  const double reach = half + g.cell;
  const auto [r0, c0] = g.cell_of(a.cwiseMin(b) - Vec2::Constant(reach));
  const auto [r1, c1] = g.cell_of(a.cwiseMax(b) + Vec2::Constant(reach));
  for (int r = std::max(0, r0); r <= std::min(g.rows - 1, r1); ++r)
    for (int c = std::max(0, c0); c <= std::min(g.cols - 1, c1); ++c) {
      const Vec2 p = g.centre(r, c);
      const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      if ((p - (a + t * (b - a))).norm() <= half) g.barrier[g.index(r, c)] = 1;
    }
}

constexpr std::array<std::array<int, 2>, 4> kSteps = {{{-1, 0}, {1, 0}, {0, -1}, {0, 1}}};

// Connected regions of free cells; those that touch the grid's border are outside (-1).
std::vector<int> free_regions(const Grid& g, int& count, std::vector<int>& cells_of) {
  std::vector<int> region(g.barrier.size(), -2);
  count = 0;
  for (int start = 0; start < static_cast<int>(region.size()); ++start) {
    if (g.barrier[start] || region[start] != -2) continue;
    std::vector<int> members{start};
    region[start] = count;
    bool border = false;
    for (size_t k = 0; k < members.size(); ++k) {
      const int r = members[k] / g.cols, c = members[k] % g.cols;
      for (const auto& [dr, dc] : kSteps) {
        if (!g.in(r + dr, c + dc)) {
          border = true;
          continue;
        }
        const int n = g.index(r + dr, c + dc);
        if (g.barrier[n] || region[n] != -2) continue;
        region[n] = count;
        members.push_back(n);
      }
    }
    if (border)
      for (int m : members) region[m] = -1;
    cells_of.push_back(border ? 0 : static_cast<int>(members.size()));
    ++count;
  }
  return region;
}

bool horizontal(const Vec2& a, const Vec2& b) {
  return std::abs(b.x() - a.x()) >= std::abs(b.y() - a.y());
}

}  // namespace

std::optional<RoomType> r2v_room_type(std::string_view category) {
  using T = RoomType;
  static const std::map<std::string_view, T> kTypes = {
      {"bedroom", T::bedroom},   {"kitchen", T::kitchen},      {"living_room", T::living_room},
      {"bathroom", T::bathroom}, {"washing_room", T::laundry}, {"restroom", T::toilet},
      {"corridor", T::hallway},  {"stairs", T::hallway},       {"entrance", T::entryway},
      {"closet", T::closet}};
  const auto it = kTypes.find(category);
  if (it == kTypes.end()) return std::nullopt;
  return it->second;
}

HousePlan import_r2v_plan(const std::string& text, const std::string& source, const std::string& id,
                          Split split, uint64_t seed, const PlanImportSettings& settings,
                          PlanImportReport* report_out) {
  PlanImportReport report;
  std::vector<Line> lines = parse_lines(text, source);
  auto refuse = [&](const std::string& why) -> HousePlan {
    throw Error(source + ": cannot be made into a house: " + why);
  };
  // The scale: given, or the one that makes the plan's median door 0.85 m wide (the plans
  // were drawn at many resolutions: their median doors run from 14 to 98 pixels).
  double scale = settings.pixels_per_metre;
  if (scale <= 0) {
    std::vector<double> widths;
    for (const Line& l : lines)
      if (l.category == "door") widths.push_back((l.b - l.a).norm());
    if (widths.empty()) return refuse("it has no doors to take its scale from (give --scale)");
    std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
    scale = widths[widths.size() / 2] / kTypicalDoorWidth;
    if (!(scale > 1)) return refuse("its doors are too small to take a scale from");
  }
  for (Line& l : lines) l.a /= scale, l.b /= scale;
  report.pixels_per_metre = scale;
  std::vector<const Line*> walls, doors, labels, balconies;
  for (const Line& l : lines) {
    if (l.category == "wall") walls.push_back(&l);
    if (l.category == "door") doors.push_back(&l);
    if (l.category == "balcony") balconies.push_back(&l);
    if (r2v_room_type(l.category)) labels.push_back(&l);
  }
  if (walls.empty()) return refuse("it has no walls");
  if (labels.empty()) return refuse("it has no room labels");

  // The grid covers the walls with a margin of outside all round.
  Vec2 lo = walls.front()->a, hi = lo;
  for (const Line* w : walls) {
    lo = lo.cwiseMin(w->a).cwiseMin(w->b);
    hi = hi.cwiseMax(w->a).cwiseMax(w->b);
  }
  if ((hi - lo).maxCoeff() > 60) return refuse("its walls span more than 60 m (check --scale)");
  Grid g;
  g.cell = settings.cell;
  g.origin = lo - Vec2::Constant(0.5);
  g.cols = static_cast<int>(std::ceil((hi.x() - lo.x() + 1.0) / g.cell));
  g.rows = static_cast<int>(std::ceil((hi.y() - lo.y() + 1.0) / g.cell));
  g.barrier.assign(static_cast<size_t>(g.rows) * g.cols, 0);
  // Walls two cells thick; doors closed like walls, so that rooms stay apart.
  const double half = g.cell;
  for (const Line* w : walls) draw_barrier(g, w->a, w->b, half, settings.gap_tolerance);
  for (const Line* d : doors) draw_barrier(g, d->a, d->b, half, 0);

  int region_count = 0;
  std::vector<int> region_cells;
  const std::vector<int> region = free_regions(g, region_count, region_cells);

  // The region a label lies in (a label drawn over a wall: the nearest free cell), or -1.
  auto region_of = [&](const Line* l) {
    auto [r, c] = g.cell_of((l->a + l->b) / 2);
    int best = -1;
    double best_d = 1e9;
    for (int dr = -6; dr <= 6; ++dr)
      for (int dc = -6; dc <= 6; ++dc)
        if (g.in(r + dr, c + dc) && !g.barrier[g.index(r + dr, c + dc)] &&
            std::hypot(dr, dc) < best_d)
          best = g.index(r + dr, c + dc), best_d = std::hypot(dr, dc);
    return best < 0 ? -1 : region[best];
  };
  const double cell_area = g.cell * g.cell;
  // A balcony is outside the house, walled or not.
  constexpr int kExcluded = -3;
  std::vector<int> room_of_region(region_count, -1);
  for (const Line* l : balconies)
    if (const int k = region_of(l); k >= 0) room_of_region[k] = kExcluded;
  // Each labelled region is a room; the first label of a region names it. An entrance label
  // in a large region marks the entrance, not a room of its own.
  std::vector<RoomType> types;
  for (const Line* l : labels) {
    const int k = region_of(l);
    if (k < 0 || room_of_region[k] == kExcluded) {
      ++report.labels_outside;
      continue;
    }
    if (l->category == "entrance" && region_cells[k] * cell_area > kLargestEntryway) continue;
    if (room_of_region[k] >= 0) {
      ++report.labels_merged;
      continue;
    }
    room_of_region[k] = static_cast<int>(types.size());
    types.push_back(*r2v_room_type(l->category));
  }
  // The annotations leave some spaces unlabelled: a large one is most often the living
  // room, a middling one a passage; the smallest are pipe shafts and wall cavities.
  for (int k = 0; k < region_count; ++k) {
    const double area = region_cells[k] * cell_area;
    if (room_of_region[k] != -1 || area < settings.min_unlabelled_room_m2) continue;
    room_of_region[k] = static_cast<int>(types.size());
    types.push_back(area >= kSmallestUnlabelledLivingRoom ? RoomType::living_room
                                                          : RoomType::hallway);
    ++report.unlabelled_rooms;
  }
  for (int& k : room_of_region)
    if (k == kExcluded) k = -1;
  if (types.empty()) return refuse("no room label lies inside its walls");

  // Labels; then the barriers, and the small unlabelled regions, go to the nearest room,
  // breadth first, so that two rooms meet on their wall's centre line.
  LabelGrid labels_grid;
  labels_grid.rows = g.rows, labels_grid.cols = g.cols;
  labels_grid.labels.assign(g.barrier.size(), kOutsideCell);
  std::deque<int> frontier;
  for (int i = 0; i < static_cast<int>(region.size()); ++i)
    if (region[i] >= 0 && room_of_region[region[i]] >= 0) {
      labels_grid.labels[i] = room_of_region[region[i]];
      frontier.push_back(i);
    }
  auto claimable = [&](int i) {
    return labels_grid.labels[i] == kOutsideCell &&
           (g.barrier[i] || (region[i] >= 0 && room_of_region[region[i]] < 0));
  };
  std::vector<int> depth(g.barrier.size(), 0);
  const int max_depth = static_cast<int>(std::ceil(0.6 / g.cell));
  while (!frontier.empty()) {
    const int i = frontier.front();
    frontier.pop_front();
    if (depth[i] >= max_depth) continue;
    const int r = i / g.cols, c = i % g.cols;
    for (const auto& [dr, dc] : kSteps) {
      if (!g.in(r + dr, c + dc)) continue;
      const int n = g.index(r + dr, c + dc);
      if (!claimable(n)) continue;
      // Barrier cells next to the outside stay outside: exterior walls end at their centre.
      bool by_outside = false;
      if (g.barrier[n])
        for (const auto& [er, ec] : kSteps)
          if (g.in(r + dr + er, c + dc + ec) && region[g.index(r + dr + er, c + dc + ec)] == -1)
            by_outside = true;
      if (by_outside) continue;
      labels_grid.labels[n] = labels_grid.labels[i];
      depth[n] = depth[i] + 1;
      frontier.push_back(n);
    }
  }

  // Rooms apart from the largest piece of the house (a store reached from outside) are left
  // out: the house must be one piece.
  {
    std::vector<int> piece(labels_grid.labels.size(), -1);
    std::vector<int> piece_size;
    for (int start = 0; start < static_cast<int>(piece.size()); ++start) {
      if (labels_grid.labels[start] < 0 || piece[start] >= 0) continue;
      const int id_of_piece = static_cast<int>(piece_size.size());
      std::vector<int> members{start};
      piece[start] = id_of_piece;
      for (size_t k = 0; k < members.size(); ++k) {
        const int r = members[k] / g.cols, c = members[k] % g.cols;
        for (const auto& [dr, dc] : kSteps) {
          if (!g.in(r + dr, c + dc)) continue;
          const int nb = g.index(r + dr, c + dc);
          if (labels_grid.labels[nb] < 0 || piece[nb] >= 0) continue;
          piece[nb] = id_of_piece;
          members.push_back(nb);
        }
      }
      piece_size.push_back(static_cast<int>(members.size()));
    }
    const int largest = static_cast<int>(std::max_element(piece_size.begin(), piece_size.end()) -
                                         piece_size.begin());
    std::vector<int> kept(types.size(), 0), renumber(types.size(), -1);
    for (size_t i = 0; i < piece.size(); ++i)
      if (piece[i] == largest) kept[labels_grid.labels[i]] = 1;
    std::vector<RoomType> kept_types;
    for (size_t k = 0; k < types.size(); ++k)
      if (kept[k]) {
        renumber[k] = static_cast<int>(kept_types.size());
        kept_types.push_back(types[k]);
      } else {
        ++report.rooms_apart;
      }
    for (size_t i = 0; i < piece.size(); ++i)
      if (labels_grid.labels[i] >= 0)
        labels_grid.labels[i] =
            piece[i] == largest ? renumber[labels_grid.labels[i]] : kOutsideCell;
    types = std::move(kept_types);
  }

  HousePlan plan;
  plan.id = id;
  plan.split = split;
  plan.seed = seed;
  plan.shape = "imported";
  plan.wall_height = 2.5;
  for (size_t k = 0; k < types.size(); ++k) {
    Room room;
    room.type = types[k];
    room.polygon = trace_outline(labels_grid, static_cast<int>(k), g.origin, g.cell);
    if (room.polygon.empty())
      return refuse("its " + std::string(name_of(types[k])) + " is not one piece without holes");
    plan.rooms.push_back(std::move(room));
  }
  {
    LabelGrid house = labels_grid;
    for (int& l : house.labels) l = l >= 0 ? 0 : kOutsideCell;
    plan.footprint = trace_outline(house, 0, g.origin, g.cell);
    if (plan.footprint.empty()) return refuse("its rooms are not one connected house");
  }
  for (const BoundarySegment& s : boundary_segments(labels_grid, g.origin, g.cell)) {
    Wall w;
    w.a = s.a, w.b = s.b, w.room_a = s.room_a, w.room_b = s.room_b;
    w.thickness = s.room_b == kOutside ? 0.2 : 0.12;
    plan.walls.push_back(w);
  }

  // Doors onto the walls they lie on: parallel, within 15 cm of the line, inside its span.
  auto add_door = [&](int wall, Vec2 centre, double width) {
    const Wall& w = plan.walls[wall];
    const double length = w.length();
    width = std::clamp(width, 0.6, std::min(1.2, length - 0.1));
    if (width < 0.6) return false;
    const Vec2 dir = (w.b - w.a) / length;
    const double t =
        std::clamp((centre - w.a).dot(dir), width / 2 + 0.05, length - width / 2 - 0.05);
    plan.doors.push_back({wall, w.a + t * dir, width, 2.1});
    return true;
  };
  for (const Line* d : doors) {
    const Vec2 centre = (d->a + d->b) / 2;
    int best = -1;
    double best_d = 0.15;
    for (size_t i = 0; i < plan.walls.size(); ++i) {
      const Wall& w = plan.walls[i];
      if (horizontal(w.a, w.b) != horizontal(d->a, d->b)) continue;
      const Vec2 dir = (w.b - w.a) / w.length();
      const double t = (centre - w.a).dot(dir);
      if (t < 0 || t > w.length()) continue;
      const double off = std::abs((centre - w.a).x() * dir.y() - (centre - w.a).y() * dir.x());
      if (off < best_d) best = static_cast<int>(i), best_d = off;
    }
    if (best < 0 || !add_door(best, centre, (d->b - d->a).norm())) ++report.doors_dropped;
  }
  // Every room joined to the first: a room (or group) the doors leave apart gets a door on
  // its longest wall to a room that is joined.
  const int n = static_cast<int>(plan.rooms.size());
  while (true) {
    std::vector<int> joined(n, 0);
    joined[0] = 1;
    for (bool grew = true; grew;) {
      grew = false;
      auto join = [&](const Wall& w) {
        if (w.exterior() || joined[w.room_a] == joined[w.room_b]) return;
        joined[w.room_a] = joined[w.room_b] = 1;
        grew = true;
      };
      for (const Door& d : plan.doors) join(plan.walls[d.wall]);
      for (const Wall& w : plan.walls)
        if (w.open) join(w);
    }
    if (std::all_of(joined.begin(), joined.end(), [](int j) { return j; })) break;
    int best = -1;
    for (size_t i = 0; i < plan.walls.size(); ++i) {
      const Wall& w = plan.walls[i];
      if (w.exterior() || joined[w.room_a] == joined[w.room_b] || w.length() < 0.7) continue;
      if (best < 0 || w.length() > plan.walls[best].length()) best = static_cast<int>(i);
    }
    if (best >= 0) {
      const Wall& w = plan.walls[best];
      add_door(best, (w.a + w.b) / 2, 0.8);
      ++report.doors_added;
      continue;
    }
    // No wall takes a door (a cupboard of a room): its longest inner wall opens instead.
    for (size_t i = 0; i < plan.walls.size(); ++i) {
      const Wall& w = plan.walls[i];
      if (w.exterior() || w.open || joined[w.room_a] == joined[w.room_b]) continue;
      if (best < 0 || w.length() > plan.walls[best].length()) best = static_cast<int>(i);
    }
    if (best < 0) return refuse("a room shares no wall with the others");
    plan.walls[best].open = true;
    ++report.walls_opened;
  }

  Rng rng(seed);
  furnish(plan, rng);
  if (const auto problem = find_plan_problem(plan)) return refuse(*problem);
  report.rooms = static_cast<int>(plan.rooms.size());
  report.doors = static_cast<int>(plan.doors.size());
  if (report_out) *report_out = report;
  return plan;
}

std::optional<std::string> walkability_problem(const House& house) {
  if (const int islands = house.navmesh.island_count(); islands != 1)
    return "its navigation mesh has " + std::to_string(islands) + " islands";
  const auto cells = room_cells(house);
  const MapGrid& grid = house.grid.grid();
  auto point = [&](int cell) {
    const Vec2 p = grid.cell_to_world(Cell{cell / grid.cols, cell % grid.cols});
    return Vec3(p.x(), 0, p.y());
  };
  const auto& rooms = house.plan().rooms;
  for (size_t k = 0; k < rooms.size(); ++k) {
    const std::string name =
        "its " + std::string(name_of(rooms[k].type)) + " (room " + std::to_string(k) + ")";
    if (cells[k].cells.empty()) return name + " has no navigable floor";
    if (k > 0 && house.navmesh.geodesic_distance(point(cells[0].cells.front()),
                                                 point(cells[k].cells.front())) >= kUnreachable)
      return name + " cannot be reached from room 0";
  }
  return std::nullopt;
}

}  // namespace unscene
