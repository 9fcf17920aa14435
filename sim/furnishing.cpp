#include "sim/furnishing.h"

#include <algorithm>
#include <cmath>
#include <queue>

#include "sim/map_grid.h"

namespace unscene {
namespace {

struct Choice {
  const char* kind;
  double weight;
};

Vec3 jitter(Rng& rng, Vec3 base, double amount) {
  for (int i = 0; i < 3; ++i)
    base[i] = std::clamp(base[i] + rng.uniform(-amount, amount), 0.0, 1.0);
  return base;
}

Vec3 pick_color(Rng& rng, const std::vector<Vec3>& palette, double amount = 0.04) {
  return jitter(rng, palette[rng.next() % palette.size()], amount);
}

const std::vector<Vec3>& palette_for(const std::string& kind) {
  static const std::vector<Vec3> paint = {
      {0.92, 0.90, 0.85}, {0.95, 0.95, 0.93}, {0.86, 0.82, 0.74}, {0.78, 0.84, 0.88},
      {0.80, 0.86, 0.78}, {0.93, 0.87, 0.70}, {0.82, 0.80, 0.80}, {0.88, 0.78, 0.74}};
  static const std::vector<Vec3> tile = {{0.90, 0.90, 0.88}, {0.70, 0.72, 0.74},
                                         {0.55, 0.65, 0.75}, {0.72, 0.45, 0.32},
                                         {0.35, 0.36, 0.38}, {0.85, 0.82, 0.74}};
  static const std::vector<Vec3> wood = {{0.62, 0.45, 0.30},
                                         {0.48, 0.33, 0.20},
                                         {0.75, 0.60, 0.42},
                                         {0.36, 0.24, 0.15},
                                         {0.80, 0.70, 0.55}};
  static const std::vector<Vec3> carpet = {{0.72, 0.66, 0.56},
                                           {0.55, 0.55, 0.58},
                                           {0.40, 0.46, 0.60},
                                           {0.50, 0.58, 0.45},
                                           {0.62, 0.42, 0.40}};
  static const std::vector<Vec3> stone = {
      {0.60, 0.58, 0.55}, {0.80, 0.78, 0.74}, {0.45, 0.44, 0.42}};
  static const std::vector<Vec3> wallpaper = {
      {0.85, 0.78, 0.70}, {0.70, 0.78, 0.82}, {0.82, 0.74, 0.80}, {0.78, 0.82, 0.70}};
  static const std::vector<Vec3> fabric = {{0.30, 0.32, 0.40}, {0.55, 0.20, 0.20},
                                           {0.45, 0.50, 0.40}, {0.70, 0.65, 0.55},
                                           {0.25, 0.25, 0.25}, {0.80, 0.80, 0.78}};
  static const std::vector<Vec3> metal = {
      {0.80, 0.80, 0.82}, {0.25, 0.25, 0.27}, {0.92, 0.92, 0.90}};
  static const std::vector<Vec3> porcelain = {{0.96, 0.96, 0.96}};
  static const std::vector<Vec3> glass = {{0.75, 0.85, 0.88}};
  if (kind == "tile") return tile;
  if (kind == "wood") return wood;
  if (kind == "carpet") return carpet;
  if (kind == "stone") return stone;
  if (kind == "wallpaper") return wallpaper;
  if (kind == "fabric") return fabric;
  if (kind == "metal") return metal;
  if (kind == "porcelain") return porcelain;
  if (kind == "glass") return glass;
  return paint;
}

std::string pick_kind(Rng& rng, const std::vector<Choice>& choices) {
  std::vector<double> weights;
  for (const Choice& c : choices) weights.push_back(c.weight);
  return choices[rng.weighted(weights)].kind;
}

std::vector<Choice> floor_choices(RoomType t) {
  switch (t) {
    case RoomType::bathroom: return {{"tile", 0.8}, {"stone", 0.15}, {"wood", 0.05}};
    case RoomType::toilet: return {{"tile", 0.85}, {"wood", 0.15}};
    case RoomType::kitchen: return {{"tile", 0.6}, {"wood", 0.25}, {"stone", 0.15}};
    case RoomType::laundry: return {{"tile", 0.7}, {"stone", 0.3}};
    case RoomType::bedroom: return {{"carpet", 0.45}, {"wood", 0.5}, {"tile", 0.05}};
    case RoomType::closet: return {{"carpet", 0.4}, {"wood", 0.6}};
    case RoomType::living_room:
      return {{"wood", 0.6}, {"carpet", 0.25}, {"tile", 0.1}, {"stone", 0.05}};
    case RoomType::dining_room: return {{"wood", 0.7}, {"tile", 0.2}, {"stone", 0.1}};
    case RoomType::office: return {{"wood", 0.6}, {"carpet", 0.4}};
    case RoomType::hallway:
    case RoomType::entryway: return {{"wood", 0.5}, {"tile", 0.3}, {"stone", 0.2}};
  }
  return {{"wood", 1}};
}

std::vector<Choice> wall_choices(RoomType t) {
  switch (t) {
    case RoomType::bathroom:
    case RoomType::toilet: return {{"tile", 0.55}, {"paint", 0.45}};
    case RoomType::kitchen: return {{"tile", 0.3}, {"paint", 0.7}};
    case RoomType::bedroom: return {{"paint", 0.75}, {"wallpaper", 0.25}};
    case RoomType::living_room:
    case RoomType::dining_room: return {{"paint", 0.85}, {"wallpaper", 0.15}};
    default: return {{"paint", 1}};
  }
}

// One piece of the furniture catalogue.
struct Item {
  const char* kind;
  double probability;
  double width_lo, width_hi;  // along the wall it backs onto
  double depth_lo, depth_hi;
  double height;
  const char* material;
  bool against_wall = true;
};

std::vector<Item> catalogue(RoomType t, bool master_bedroom) {
  switch (t) {
    case RoomType::bedroom:
      return {{"bed", 1.0, master_bedroom ? 1.4 : 0.9, master_bedroom ? 1.8 : 1.4, 2.0, 2.1, 0.55,
               "fabric"},
              {"nightstand", 0.8, 0.4, 0.5, 0.4, 0.45, 0.55, "wood"},
              {"wardrobe", 0.8, 1.0, 2.0, 0.6, 0.6, 2.0, "wood"},
              {"dresser", 0.4, 0.8, 1.2, 0.5, 0.5, 0.85, "wood"},
              {"desk", 0.3, 1.0, 1.4, 0.6, 0.6, 0.75, "wood"}};
    case RoomType::living_room:
      return {{"sofa", 1.0, 1.8, 2.4, 0.9, 0.95, 0.85, "fabric"},
              {"tv_stand", 0.85, 1.2, 1.8, 0.45, 0.45, 0.5, "wood"},
              {"armchair", 0.6, 0.8, 0.9, 0.8, 0.9, 0.85, "fabric"},
              {"coffee_table", 0.6, 1.0, 1.2, 0.6, 0.6, 0.45, "wood", false},
              {"bookshelf", 0.4, 0.8, 1.2, 0.35, 0.35, 1.8, "wood"},
              {"plant", 0.4, 0.4, 0.45, 0.4, 0.45, 1.2, "fabric"}};
    case RoomType::kitchen:
      return {{"counter", 1.0, 1.8, 3.0, 0.6, 0.6, 0.9, "stone"},
              {"fridge", 0.95, 0.7, 0.8, 0.7, 0.7, 1.8, "metal"},
              {"stove", 0.9, 0.6, 0.6, 0.6, 0.6, 0.9, "metal"},
              {"counter", 0.5, 1.2, 2.0, 0.6, 0.6, 0.9, "stone"},
              {"kitchen_island", 0.25, 1.2, 1.6, 0.8, 0.9, 0.9, "stone", false}};
    case RoomType::dining_room:
      return {{"dining_table", 1.0, 1.4, 2.0, 0.9, 1.0, 0.75, "wood", false},
              {"sideboard", 0.5, 1.2, 1.6, 0.45, 0.45, 0.85, "wood"}};
    case RoomType::bathroom:
      return {{"toilet", 1.0, 0.4, 0.45, 0.65, 0.7, 0.75, "porcelain"},
              {"sink", 1.0, 0.6, 1.0, 0.5, 0.5, 0.85, "porcelain"},
              {"bathtub", 0.5, 1.6, 1.7, 0.75, 0.8, 0.55, "porcelain"},
              {"shower", 0.6, 0.9, 0.9, 0.9, 0.9, 2.0, "glass"}};
    case RoomType::toilet:
      return {{"toilet", 1.0, 0.4, 0.45, 0.65, 0.7, 0.75, "porcelain"},
              {"sink", 0.8, 0.45, 0.5, 0.35, 0.35, 0.85, "porcelain"}};
    case RoomType::office:
      return {{"desk", 1.0, 1.2, 1.6, 0.7, 0.7, 0.75, "wood"},
              {"bookshelf", 0.8, 0.8, 1.2, 0.35, 0.35, 1.8, "wood"},
              {"filing_cabinet", 0.5, 0.5, 0.5, 0.6, 0.6, 0.7, "metal"}};
    case RoomType::laundry:
      return {{"washer", 1.0, 0.6, 0.6, 0.6, 0.6, 0.85, "metal"},
              {"dryer", 0.7, 0.6, 0.6, 0.6, 0.6, 0.85, "metal"},
              {"shelf", 0.5, 0.8, 1.2, 0.4, 0.4, 1.8, "wood"}};
    case RoomType::entryway:
      return {{"shoe_cabinet", 0.7, 0.8, 1.2, 0.35, 0.35, 1.0, "wood"},
              {"coat_rack", 0.4, 0.4, 0.4, 0.4, 0.4, 1.8, "metal"}};
    case RoomType::closet:
      return {{"shelf", 1.0, 0.8, 1.6, 0.4, 0.5, 2.0, "wood"},
              {"shelf", 0.5, 0.8, 1.2, 0.4, 0.4, 2.0, "wood"}};
    case RoomType::hallway: return {{"console", 0.3, 0.8, 1.0, 0.3, 0.3, 0.8, "wood"}};
  }
  return {};
}

constexpr double kWallInset = 0.11;  // more than half the thickest interior wall
constexpr double kAgentRadius = 0.1;

// Where a piece must not stand: in front of doorways and windows (tall pieces only).
std::vector<Rect> keep_clear(const HousePlan& plan, int room, double height) {
  std::vector<Rect> zones;
  for (const Door& d : plan.doors) {
    const Wall& w = plan.walls[d.wall];
    if (w.room_a != room && w.room_b != room) continue;
    const Vec2 dir = (w.b - w.a).normalized();
    const Vec2 normal(-dir.y(), dir.x());
    const Vec2 half_along = (d.width / 2 + 0.15) * dir.cwiseAbs();
    const Vec2 deep = 1.0 * normal.cwiseAbs();
    zones.push_back({d.center - half_along - deep, d.center + half_along + deep});
  }
  for (const Window& win : plan.windows) {
    const Wall& w = plan.walls[win.wall];
    if (w.room_a != room || height <= win.sill_height) continue;
    const Vec2 dir = (w.b - w.a).normalized();
    const Vec2 half_along = (win.width / 2) * dir.cwiseAbs();
    const Vec2 normal(-dir.y(), dir.x());
    const Vec2 deep = 0.5 * normal.cwiseAbs();
    zones.push_back({win.center - half_along - deep, win.center + half_along + deep});
  }
  return zones;
}

bool rect_inside_room(const Polygon& polygon, const Rect& r) {
  constexpr double kStep = 0.05;
  for (double x = r.min.x(); x <= r.max.x() + 1e-9; x += kStep)
    for (double z = r.min.y(); z <= r.max.y() + 1e-9; z += kStep) {
      const Vec2 p(std::min(x, r.max.x()), std::min(z, r.max.y()));
      if (!contains_with_margin(polygon, p, kWallInset - 0.005)) return false;
    }
  return true;
}

// Yaw (degrees) of a direction on the floor, with Habitat's forward = -Z at yaw 0.
int facing_of(const Vec2& direction) {
  const double yaw = std::atan2(-direction.x(), -direction.y()) * 180.0 / M_PI;
  return (static_cast<int>(std::lround(yaw)) + 360) % 360;
}

struct Placement {
  Rect footprint;
  int facing_deg;
};

// A spot against one of the room's walls, facing into the room.
std::optional<Placement> against_wall(const Polygon& polygon, Rng& rng, double width,
                                      double depth) {
  const size_t n = polygon.size();
  const size_t first = rng.next() % n;
  for (size_t k = 0; k < n; ++k) {
    const Vec2& a = polygon[(first + k) % n];
    const Vec2& b = polygon[(first + k + 1) % n];
    const double length = (b - a).norm();
    if (length < width + 2 * kWallInset) continue;
    const Vec2 dir = (b - a) / length;
    const Vec2 inward(-dir.y(), dir.x());  // the interior lies left of a CCW edge
    const double t = rng.uniform(kWallInset + width / 2, length - kWallInset - width / 2);
    const Vec2 center = a + t * dir + (kWallInset + depth / 2 + 0.01) * inward;
    const Vec2 half = 0.5 * (width * dir.cwiseAbs() + depth * inward.cwiseAbs());
    Placement p{{center - half, center + half}, facing_of(inward)};
    if (rect_inside_room(polygon, p.footprint)) return p;
  }
  return std::nullopt;
}

std::optional<Placement> free_standing(const Polygon& polygon, Rng& rng, double width,
                                       double depth) {
  const Rect box = bounding_rect(polygon);
  const bool along_x = box.width() >= box.depth();
  const Vec2 half = along_x ? Vec2(width / 2, depth / 2) : Vec2(depth / 2, width / 2);
  for (int tries = 0; tries < 8; ++tries) {
    const Vec2 center = box.center() + Vec2(rng.uniform(-0.15, 0.15) * box.width(),
                                            rng.uniform(-0.15, 0.15) * box.depth());
    Placement p{{center - half, center + half}, along_x ? 0 : 90};
    if (rect_inside_room(polygon, p.footprint.inflated(0.6))) return p;
  }
  return std::nullopt;
}

}  // namespace

bool room_stays_walkable(const HousePlan& plan, int room, const std::vector<Rect>& obstacles) {
  const Polygon& polygon = plan.rooms[room].polygon;
  const MapGrid grid = MapGrid::covering(bounding_rect(polygon), 0.1, 0.5);
  std::vector<uint8_t> free(grid.size(), 0);
  const double clearance = kWallInset + kAgentRadius;
  for (int r = 0; r < grid.rows; ++r)
    for (int c = 0; c < grid.cols; ++c) {
      const Vec2 p = grid.cell_to_world({r, c});
      bool ok = contains_with_margin(polygon, p, clearance);
      for (const Rect& o : obstacles)
        if (ok && o.inflated(kAgentRadius + 0.05).contains(p)) ok = false;
      free[grid.index({r, c})] = ok;
    }
  // Doorway approach cells, just inside the room.
  std::vector<int> approaches;
  auto add_approach = [&](const Vec2& center, const Wall& w) {
    const Vec2 dir = (w.b - w.a).normalized();
    Vec2 inward(-dir.y(), dir.x());
    if (!contains(polygon, center + 0.05 * inward)) inward = -inward;
    const Vec2 p = center + 0.35 * inward;
    int found = -1;
    double best = 0.25;
    for (int r = 0; r < grid.rows; ++r)
      for (int c = 0; c < grid.cols; ++c) {
        const double d = (grid.cell_to_world({r, c}) - p).norm();
        if (free[grid.index({r, c})] && d < best) best = d, found = grid.index({r, c});
      }
    approaches.push_back(found);
  };
  for (const Door& d : plan.doors) {
    const Wall& w = plan.walls[d.wall];
    if (w.room_a == room || w.room_b == room) add_approach(d.center, w);
  }
  for (const Wall& w : plan.walls)
    if (w.open && (w.room_a == room || w.room_b == room)) add_approach(0.5 * (w.a + w.b), w);
  if (approaches.empty()) return false;
  if (std::find(approaches.begin(), approaches.end(), -1) != approaches.end()) return false;
  // Flood fill from the first doorway.
  std::vector<uint8_t> seen(grid.size(), 0);
  std::queue<int> queue;
  queue.push(approaches[0]);
  seen[approaches[0]] = 1;
  bool deep_spot = false;
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop();
    const Cell cell{i / grid.cols, i % grid.cols};
    if (!deep_spot && distance_to_boundary(polygon, grid.cell_to_world(cell)) >= 0.3 + kWallInset)
      deep_spot = true;
    for (const Cell& next : {Cell{cell.row - 1, cell.col}, Cell{cell.row + 1, cell.col},
                             Cell{cell.row, cell.col - 1}, Cell{cell.row, cell.col + 1}}) {
      if (!grid.in_bounds(next)) continue;
      const int j = grid.index(next);
      if (free[j] && !seen[j]) seen[j] = 1, queue.push(j);
    }
  }
  if (!deep_spot) return false;
  // No pockets: every free cell is reachable, or the navmesh would grow a separate island.
  for (int i = 0; i < grid.size(); ++i)
    if (free[i] && !seen[i]) return false;
  return true;
}

void furnish(HousePlan& plan, Rng& rng) {
  const Vec3 house_paint = pick_color(rng, palette_for("paint"), 0.02);
  bool master_done = false;
  for (Room& room : plan.rooms) {
    room.floor.kind = pick_kind(rng, floor_choices(room.type));
    room.floor.color = pick_color(rng, palette_for(room.floor.kind));
    room.wall.kind = pick_kind(rng, wall_choices(room.type));
    room.wall.color = room.wall.kind == "paint" && rng.bernoulli(0.6)
                          ? house_paint
                          : pick_color(rng, palette_for(room.wall.kind));
  }
  for (size_t r = 0; r < plan.rooms.size(); ++r) {
    const Room& room = plan.rooms[r];
    const bool master = room.type == RoomType::bedroom && !master_done;
    if (room.type == RoomType::bedroom) master_done = true;
    std::vector<Rect> placed;
    bool has_bath_fixture = false;
    for (const Item& item : catalogue(room.type, master)) {
      if (!rng.bernoulli(item.probability)) continue;
      const std::string kind = item.kind;
      // A bathroom gets a tub or a shower, rarely both.
      if ((kind == "bathtub" || kind == "shower") && has_bath_fixture && rng.bernoulli(0.9))
        continue;
      const double width = rng.uniform(item.width_lo, item.width_hi);
      const double depth = rng.uniform(item.depth_lo, item.depth_hi);
      const auto clear = keep_clear(plan, static_cast<int>(r), item.height);
      for (int tries = 0; tries < 12; ++tries) {
        const auto spot = item.against_wall ? against_wall(room.polygon, rng, width, depth)
                                            : free_standing(room.polygon, rng, width, depth);
        if (!spot) break;
        const Rect fp = spot->footprint;
        const bool blocked =
            std::any_of(placed.begin(), placed.end(),
                        [&](const Rect& o) { return o.inflated(0.05).overlaps(fp); }) ||
            std::any_of(clear.begin(), clear.end(), [&](const Rect& o) { return o.overlaps(fp); });
        if (blocked) continue;
        std::vector<Rect> trial = placed;
        trial.push_back(fp);
        if (!room_stays_walkable(plan, static_cast<int>(r), trial)) continue;
        placed = std::move(trial);
        Furniture f;
        f.kind = kind;
        f.room = static_cast<int>(r);
        f.center = fp.center();
        f.size = Vec3(fp.width(), item.height, fp.depth());
        f.facing_deg = spot->facing_deg;
        f.material = {item.material, pick_color(rng, palette_for(item.material), 0.05)};
        plan.furniture.push_back(f);
        if (kind == "bathtub" || kind == "shower") has_bath_fixture = true;
        break;
      }
    }
    // Chairs around the dining table, where they fit.
    for (size_t i = 0; i < plan.furniture.size(); ++i) {
      if (plan.furniture[i].room != static_cast<int>(r) || plan.furniture[i].kind != "dining_table")
        continue;
      const Rect table = plan.furniture[i].footprint();
      const bool long_x = table.width() >= table.depth();
      const Material chair_material{"wood", pick_color(rng, palette_for("wood"), 0.03)};
      std::vector<std::pair<Vec2, Vec2>> seats;  // centre, direction the chair faces
      for (double side : {-1.0, 1.0})
        for (double along : {-0.25, 0.25}) {
          const Vec2 c = long_x ? Vec2(table.center().x() + along * table.width(),
                                       side > 0 ? table.max.y() + 0.25 : table.min.y() - 0.25)
                                : Vec2(side > 0 ? table.max.x() + 0.25 : table.min.x() - 0.25,
                                       table.center().y() + along * table.depth());
          seats.push_back({c, long_x ? Vec2(0, -side) : Vec2(-side, 0)});
        }
      for (const auto& [c, facing] : seats) {
        const Rect fp{c - Vec2(0.22, 0.22), c + Vec2(0.22, 0.22)};
        if (!rect_inside_room(room.polygon, fp)) continue;
        const auto clear = keep_clear(plan, static_cast<int>(r), 0.9);
        const bool blocked =
            std::any_of(
                placed.begin(), placed.end(),
                [&](const Rect& o) { return o != table && o.inflated(0.02).overlaps(fp); }) ||
            std::any_of(clear.begin(), clear.end(), [&](const Rect& o) { return o.overlaps(fp); });
        if (blocked) continue;
        std::vector<Rect> trial = placed;
        trial.push_back(fp);
        if (!room_stays_walkable(plan, static_cast<int>(r), trial)) continue;
        placed = std::move(trial);
        plan.furniture.push_back({"chair", static_cast<int>(r), c, Vec3(0.44, 0.9, 0.44),
                                  facing_of(facing), chair_material});
      }
      break;
    }
  }
}

}  // namespace unscene
