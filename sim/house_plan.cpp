#include "sim/house_plan.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <set>

#include "sim/error.h"
#include "sim/io.h"
#include "sim/rounding.h"

namespace unscene {
namespace {

using json = nlohmann::ordered_json;

double round_mm(double v) { return round_to(v, 3); }

json point_json(const Vec2& p) { return json::array({round_mm(p.x()), round_mm(p.y())}); }
json vec3_json(const Vec3& v) {
  return json::array({round_mm(v.x()), round_mm(v.y()), round_mm(v.z())});
}
json material_json(const Material& m) {
  return {{"kind", m.kind},
          {"color",
           json::array({round_mm(m.color.x()), round_mm(m.color.y()), round_mm(m.color.z())})}};
}

// Reads fields with errors that name the source, the element and the field.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& problem) const {
    throw Error(source_ + ": " + (where.empty() ? "" : where + ": ") + problem);
  }

  const json& field(const json& object, const char* key, const std::string& where) const {
    if (!object.is_object()) fail(where, "expected an object");
    const auto it = object.find(key);
    if (it == object.end()) fail(where, std::string("missing field '") + key + "'");
    return *it;
  }

  double number(const json& object, const char* key, const std::string& where) const {
    const json& v = field(object, key, where);
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      fail(where, std::string("field '") + key + "' must be a finite number");
    return v.get<double>();
  }

  int integer(const json& object, const char* key, const std::string& where) const {
    const json& v = field(object, key, where);
    if (!v.is_number_integer()) fail(where, std::string("field '") + key + "' must be an integer");
    return v.get<int>();
  }

  bool boolean(const json& object, const char* key, const std::string& where) const {
    const json& v = field(object, key, where);
    if (!v.is_boolean()) fail(where, std::string("field '") + key + "' must be true or false");
    return v.get<bool>();
  }

  std::string text(const json& object, const char* key, const std::string& where) const {
    const json& v = field(object, key, where);
    if (!v.is_string()) fail(where, std::string("field '") + key + "' must be a string");
    return v.get<std::string>();
  }

  const json& array(const json& object, const char* key, const std::string& where) const {
    const json& v = field(object, key, where);
    if (!v.is_array()) fail(where, std::string("field '") + key + "' must be an array");
    return v;
  }

  Vec2 point(const json& v, const std::string& where) const {
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      fail(where, "expected a point [x, z]");
    return {v[0].get<double>(), v[1].get<double>()};
  }

  Vec3 vec3(const json& v, const std::string& where) const {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number())
      fail(where, "expected three numbers");
    return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
  }

  Polygon polygon(const json& v, const std::string& where) const {
    if (!v.is_array() || v.size() < 3) fail(where, "a polygon needs at least 3 points");
    Polygon p;
    for (size_t i = 0; i < v.size(); ++i) p.push_back(point(v[i], where));
    return p;
  }

  Material material(const json& object, const char* key, const std::string& where) const {
    const json& m = field(object, key, where);
    const std::string at = where + "." + key;
    return {text(m, "kind", at), vec3(field(m, "color", at), at + ".color")};
  }

  int index(const json& object, const char* key, const std::string& where, int count,
            bool allow_outside) const {
    const int i = integer(object, key, where);
    if (i >= count || i < (allow_outside ? kOutside : 0))
      fail(where, std::string("field '") + key + "' = " + std::to_string(i) + " is out of range");
    return i;
  }

 private:
  std::string source_;
};

}  // namespace

std::string_view name_of(Split split) {
  switch (split) {
    case Split::train: return "train";
    case Split::val: return "val";
    case Split::test: return "test";
  }
  return "train";
}

std::optional<Split> parse_split(std::string_view name) {
  for (Split s : {Split::train, Split::val, Split::test})
    if (name_of(s) == name) return s;
  return std::nullopt;
}

double HousePlan::floor_area() const {
  double area = 0;
  for (const Room& room : rooms) area += signed_area(room.polygon);
  return area;
}

std::vector<std::vector<int>> HousePlan::room_connections() const {
  std::vector<std::set<int>> sets(rooms.size());
  auto link = [&](const Wall& w) {
    if (w.exterior()) return;
    sets[w.room_a].insert(w.room_b);
    sets[w.room_b].insert(w.room_a);
  };
  for (const Door& d : doors) link(walls[d.wall]);
  for (const Wall& w : walls)
    if (w.open) link(w);
  std::vector<std::vector<int>> out(rooms.size());
  for (size_t i = 0; i < rooms.size(); ++i) out[i].assign(sets[i].begin(), sets[i].end());
  return out;
}

std::string to_json_text(const HousePlan& plan) {
  json j;
  j["format"] = "unscene.house";
  j["version"] = plan.version;
  j["id"] = plan.id;
  j["split"] = std::string(name_of(plan.split));
  // 64-bit seeds do not survive a round trip through a double, so they are written as text.
  j["seed"] = std::to_string(plan.seed);
  j["shape"] = plan.shape;
  j["wall_height"] = round_mm(plan.wall_height);
  j["footprint"] = json::array();
  for (const Vec2& p : plan.footprint) j["footprint"].push_back(point_json(p));
  j["rooms"] = json::array();
  for (size_t i = 0; i < plan.rooms.size(); ++i) {
    const Room& r = plan.rooms[i];
    json room = {{"id", i}, {"type", std::string(name_of(r.type))}, {"polygon", json::array()}};
    for (const Vec2& p : r.polygon) room["polygon"].push_back(point_json(p));
    room["floor"] = material_json(r.floor);
    room["wall"] = material_json(r.wall);
    j["rooms"].push_back(room);
  }
  j["walls"] = json::array();
  for (const Wall& w : plan.walls)
    j["walls"].push_back({{"a", point_json(w.a)},
                          {"b", point_json(w.b)},
                          {"rooms", json::array({w.room_a, w.room_b})},
                          {"thickness", round_mm(w.thickness)},
                          {"open", w.open}});
  j["doors"] = json::array();
  for (const Door& d : plan.doors)
    j["doors"].push_back({{"wall", d.wall},
                          {"center", point_json(d.center)},
                          {"width", round_mm(d.width)},
                          {"height", round_mm(d.height)}});
  j["windows"] = json::array();
  for (const Window& w : plan.windows)
    j["windows"].push_back({{"wall", w.wall},
                            {"center", point_json(w.center)},
                            {"width", round_mm(w.width)},
                            {"sill_height", round_mm(w.sill_height)},
                            {"height", round_mm(w.height)}});
  j["furniture"] = json::array();
  for (const Furniture& f : plan.furniture)
    j["furniture"].push_back({{"kind", f.kind},
                              {"room", f.room},
                              {"center", point_json(f.center)},
                              {"size", vec3_json(f.size)},
                              {"facing_deg", f.facing_deg},
                              {"material", material_json(f.material)}});
  // One line per key, and one line per element of the long lists: diffable and readable.
  std::string text = "{\n";
  bool first = true;
  for (const auto& [key, value] : j.items()) {
    text += first ? "" : ",\n";
    first = false;
    text += "  " + json(key).dump() + ": ";
    if (value.is_array() && !value.empty() && value[0].is_object()) {
      text += "[\n";
      for (size_t i = 0; i < value.size(); ++i)
        text += "    " + value[i].dump() + (i + 1 < value.size() ? ",\n" : "\n");
      text += "  ]";
    } else {
      text += value.dump();
    }
  }
  return text + "\n}\n";
}

HousePlan parse_house_plan(const std::string& text, const std::string& source) {
  Reader read(source);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    const bool truncated = e.id == 101 && text.find_first_not_of(" \t\r\n") != std::string::npos;
    read.fail("", truncated ? "not valid JSON (truncated?) at byte " + std::to_string(e.byte)
                            : "not valid JSON at byte " + std::to_string(e.byte));
  } catch (const json::exception& e) {
    // Numbers beyond a double (1e999) are out_of_range, not parse errors.
    const std::string what = e.what();
    read.fail("", "not valid JSON: " + what.substr(what.find("] ") + 2));
  }
  if (!j.is_object()) read.fail("", "expected a JSON object");
  if (read.text(j, "format", "") != "unscene.house") read.fail("", "not an unscene house plan");
  HousePlan plan;
  plan.version = read.integer(j, "version", "");
  if (plan.version != kHousePlanVersion)
    read.fail("", "unsupported plan version " + std::to_string(plan.version) + " (expected " +
                      std::to_string(kHousePlanVersion) + ")");
  plan.id = read.text(j, "id", "");
  const std::string split = read.text(j, "split", "");
  const auto parsed_split = parse_split(split);
  if (!parsed_split) read.fail("", "unknown split '" + split + "'");
  plan.split = *parsed_split;
  try {
    plan.seed = std::stoull(read.text(j, "seed", ""));
  } catch (const std::exception&) {
    read.fail("", "field 'seed' must be a decimal integer");
  }
  plan.shape = read.text(j, "shape", "");
  plan.wall_height = read.number(j, "wall_height", "");
  plan.footprint = read.polygon(read.field(j, "footprint", ""), "footprint");

  const json& rooms = read.array(j, "rooms", "");
  for (size_t i = 0; i < rooms.size(); ++i) {
    const std::string where = "rooms[" + std::to_string(i) + "]";
    if (read.integer(rooms[i], "id", where) != static_cast<int>(i))
      read.fail(where, "field 'id' must equal the room's position in the list");
    Room room;
    const std::string type = read.text(rooms[i], "type", where);
    const auto parsed = parse_room_type(type);
    if (!parsed) read.fail(where, "unknown room type '" + type + "'");
    room.type = *parsed;
    room.polygon = read.polygon(read.field(rooms[i], "polygon", where), where + ".polygon");
    room.floor = read.material(rooms[i], "floor", where);
    room.wall = read.material(rooms[i], "wall", where);
    plan.rooms.push_back(room);
  }
  const int room_count = static_cast<int>(plan.rooms.size());

  const json& walls = read.array(j, "walls", "");
  for (size_t i = 0; i < walls.size(); ++i) {
    const std::string where = "walls[" + std::to_string(i) + "]";
    Wall w;
    w.a = read.point(read.field(walls[i], "a", where), where + ".a");
    w.b = read.point(read.field(walls[i], "b", where), where + ".b");
    const json& pair = read.field(walls[i], "rooms", where);
    if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number_integer() ||
        !pair[1].is_number_integer())
      read.fail(where, "field 'rooms' must be two room indices");
    w.room_a = pair[0].get<int>();
    w.room_b = pair[1].get<int>();
    if (w.room_a < 0 || w.room_a >= room_count || w.room_b < kOutside || w.room_b >= room_count)
      read.fail(where, "field 'rooms' names a room that does not exist");
    w.thickness = read.number(walls[i], "thickness", where);
    w.open = read.boolean(walls[i], "open", where);
    plan.walls.push_back(w);
  }
  const int wall_count = static_cast<int>(plan.walls.size());

  const json& doors = read.array(j, "doors", "");
  for (size_t i = 0; i < doors.size(); ++i) {
    const std::string where = "doors[" + std::to_string(i) + "]";
    Door d;
    d.wall = read.index(doors[i], "wall", where, wall_count, false);
    d.center = read.point(read.field(doors[i], "center", where), where + ".center");
    d.width = read.number(doors[i], "width", where);
    d.height = read.number(doors[i], "height", where);
    plan.doors.push_back(d);
  }
  const json& windows = read.array(j, "windows", "");
  for (size_t i = 0; i < windows.size(); ++i) {
    const std::string where = "windows[" + std::to_string(i) + "]";
    Window w;
    w.wall = read.index(windows[i], "wall", where, wall_count, false);
    w.center = read.point(read.field(windows[i], "center", where), where + ".center");
    w.width = read.number(windows[i], "width", where);
    w.sill_height = read.number(windows[i], "sill_height", where);
    w.height = read.number(windows[i], "height", where);
    plan.windows.push_back(w);
  }
  const json& furniture = read.array(j, "furniture", "");
  for (size_t i = 0; i < furniture.size(); ++i) {
    const std::string where = "furniture[" + std::to_string(i) + "]";
    Furniture f;
    f.kind = read.text(furniture[i], "kind", where);
    f.room = read.index(furniture[i], "room", where, room_count, false);
    f.center = read.point(read.field(furniture[i], "center", where), where + ".center");
    f.size = read.vec3(read.field(furniture[i], "size", where), where + ".size");
    f.facing_deg = read.integer(furniture[i], "facing_deg", where);
    f.material = read.material(furniture[i], "material", where);
    plan.furniture.push_back(f);
  }

  if (const auto problem = find_plan_problem(plan)) read.fail("", *problem);
  return plan;
}

HousePlan load_house_plan(const std::filesystem::path& path) {
  return parse_house_plan(read_file(path), path.string());
}

void save_house_plan(const HousePlan& plan, const std::filesystem::path& path) {
  write_file_atomic(path, to_json_text(plan));
}

namespace {

std::string describe_room(const HousePlan& plan, int i) {
  return "room " + std::to_string(i) + " (" + std::string(name_of(plan.rooms[i].type)) + ")";
}

// Plans describe buildings: coordinates within 10 km of the origin (houses may sit anywhere
// near it, negative coordinates included), a footprint at most 100 m across, furniture at
// most 100 m wide or deep (docs/formats.md). Far larger numbers used to reach Recast, whose
// grid is sized by the scene's bounds (a crash, not an error).
constexpr double kMaxCoordinateM = 1e4;
constexpr double kMaxExtentM = 100;
constexpr double kMaxFurnitureM = 100;
constexpr double kSiteMarginM = 0.5;

std::string metres(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g m", v);
  return text;
}

std::string point_text(const Vec2& p) {
  char text[64];
  std::snprintf(text, sizeof text, "[%g, %g]", p.x(), p.y());
  return text;
}

// Orientation of c against the line ab: > 0 left, < 0 right, 0 on it (within rounding).
int orientation(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double cross = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
  constexpr double kEpsilon = 1e-9;
  return cross > kEpsilon ? 1 : cross < -kEpsilon ? -1 : 0;
}

bool on_segment_box(const Vec2& a, const Vec2& b, const Vec2& p) {
  constexpr double kEpsilon = 1e-9;
  return p.x() >= std::min(a.x(), b.x()) - kEpsilon && p.x() <= std::max(a.x(), b.x()) + kEpsilon &&
         p.y() >= std::min(a.y(), b.y()) - kEpsilon && p.y() <= std::max(a.y(), b.y()) + kEpsilon;
}

// Closed segments ab and cd share a point.
bool segments_touch(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const int o1 = orientation(a, b, c), o2 = orientation(a, b, d), o3 = orientation(c, d, a),
            o4 = orientation(c, d, b);
  if (o1 != o2 && o3 != o4 && o1 * o2 <= 0 && o3 * o4 <= 0) return true;
  return (o1 == 0 && on_segment_box(a, b, c)) || (o2 == 0 && on_segment_box(a, b, d)) ||
         (o3 == 0 && on_segment_box(c, d, a)) || (o4 == 0 && on_segment_box(c, d, b));
}

// Why a polygon cannot be a room or a footprint: a coordinate out of range, a repeated
// vertex, or edges that cross, touch or double back (a figure-8, a pentagram, a rectangle
// walked twice all have a positive signed area, so the area test alone lets them through).
std::optional<std::string> polygon_problem(const Polygon& p, const std::string& name) {
  if (p.size() < 3) return name + " needs at least 3 points";
  for (size_t i = 0; i < p.size(); ++i)
    if (!p[i].allFinite() || p[i].cwiseAbs().maxCoeff() > kMaxCoordinateM)
      return name + "[" + std::to_string(i) + "] = " + point_text(p[i]) +
             " is out of range (|x|, |z| <= " + metres(kMaxCoordinateM) + ")";
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i)
    for (size_t k = i + 1; k < n; ++k)
      if ((p[i] - p[k]).norm() < 1e-6)
        return name + " repeats the vertex " + point_text(p[i]) + " (points " + std::to_string(i) +
               " and " + std::to_string(k) + ")";
  for (size_t i = 0; i < n; ++i) {
    const Vec2 &a = p[i], &b = p[(i + 1) % n];
    for (size_t k = i + 1; k < n; ++k) {
      const Vec2 &c = p[k], &d = p[(k + 1) % n];
      const bool next = k == i + 1, previous = (k + 1) % n == i;
      if (next || previous) {
        // Neighbouring edges share one vertex; they must not run back along each other.
        const Vec2& shared = next ? b : a;
        const Vec2& before = next ? a : b;
        const Vec2& after = next ? d : c;
        if (orientation(before, shared, after) == 0 && (before - shared).dot(after - shared) > 0)
          return name + " doubles back on itself at " + point_text(shared);
        continue;
      }
      if (segments_touch(a, b, c, d))
        return name + " intersects itself (edges " + std::to_string(i) + " and " +
               std::to_string(k) + ")";
    }
  }
  return std::nullopt;
}

const char* const kMaterialKinds[] = {"paint",   "tile",      "wood",   "carpet",
                                      "stone",   "wallpaper", "fabric", "metal",
                                      "plastic", "porcelain", "glass"};

std::optional<std::string> material_problem(const Material& m, const std::string& name) {
  if (std::find(std::begin(kMaterialKinds), std::end(kMaterialKinds), m.kind) ==
      std::end(kMaterialKinds))
    return name + ".kind '" + m.kind + "' is not a known material";
  if (!m.color.allFinite() || (m.color.array() < 0).any() || (m.color.array() > 1).any())
    return name + ".color must be linear RGB in [0, 1]";
  return std::nullopt;
}

// True when p lies on segment ab within `tolerance` metres.
bool on_segment(const Vec2& p, const Vec2& a, const Vec2& b, double tolerance) {
  return distance_to_segment(p, a, b) <= tolerance;
}

}  // namespace

std::optional<std::string> find_plan_problem(const HousePlan& plan) {
  if (plan.rooms.empty()) return "the plan has no rooms";
  if (plan.wall_height < 2.0 || plan.wall_height > 5.0) return "wall_height must lie in [2, 5] m";
  // Ranges first: every later check (and the navmesh's grid, sized by the scene's bounds)
  // assumes coordinates of a building, not 1e300.
  if (auto problem = polygon_problem(plan.footprint, "footprint")) return problem;
  const Rect footprint = bounding_rect(plan.footprint);
  if (footprint.width() > kMaxExtentM || footprint.depth() > kMaxExtentM)
    return "the footprint spans " + metres(std::max(footprint.width(), footprint.depth())) +
           ", more than " + metres(kMaxExtentM);
  // Everything built stands on the footprint, give or take a wall's thickness.
  const Rect site{footprint.min - Vec2(kSiteMarginM, kSiteMarginM),
                  footprint.max + Vec2(kSiteMarginM, kSiteMarginM)};
  auto off_site = [&](const Vec2& p) { return !site.contains(p); };
  for (size_t i = 0; i < plan.rooms.size(); ++i) {
    const Room& room = plan.rooms[i];
    const std::string name = "rooms[" + std::to_string(i) + "]";
    if (auto problem = polygon_problem(room.polygon, name + ".polygon")) return problem;
    for (const Vec2& p : room.polygon)
      if (off_site(p)) return name + ".polygon reaches " + point_text(p) + ", off the footprint";
    if (auto problem = material_problem(room.floor, name + ".floor")) return problem;
    if (auto problem = material_problem(room.wall, name + ".wall")) return problem;
  }
  for (size_t i = 0; i < plan.rooms.size(); ++i) {
    const Polygon& p = plan.rooms[i].polygon;
    if (signed_area(p) <= 0.25)
      return describe_room(plan, static_cast<int>(i)) + " has a degenerate or clockwise polygon";
  }
  for (size_t i = 0; i < plan.walls.size(); ++i)
    for (const Vec2& p : {plan.walls[i].a, plan.walls[i].b})
      if (off_site(p))
        return "walls[" + std::to_string(i) + "] reaches " + point_text(p) + ", off the footprint";
  for (size_t i = 0; i < plan.furniture.size(); ++i) {
    const Furniture& f = plan.furniture[i];
    const std::string name = "furniture[" + std::to_string(i) + "]";
    if (!f.center.allFinite() || off_site(f.center))
      return name + ".center " + point_text(f.center) + " is off the footprint";
    if (!f.size.allFinite() || (f.size.array() <= 0).any() || f.size.x() > kMaxFurnitureM ||
        f.size.z() > kMaxFurnitureM || f.size.y() > plan.wall_height)
      return name + ".size must be positive, at most " + metres(kMaxFurnitureM) +
             " wide and deep and at most wall_height high";
    const Rect box = f.footprint();
    if (off_site(box.min) || off_site(box.max)) return name + " reaches off the footprint";
    if (f.facing_deg != 0 && f.facing_deg != 90 && f.facing_deg != 180 && f.facing_deg != 270)
      return name + ".facing_deg must be 0, 90, 180 or 270, not " + std::to_string(f.facing_deg);
    if (f.kind.empty()) return name + ".kind is empty";
    if (auto problem = material_problem(f.material, name + ".material")) return problem;
  }
  // Overlap: sample the intersection of bounding boxes on a 5 cm lattice, away from edges.
  constexpr double kStep = 0.05;
  for (size_t i = 0; i < plan.rooms.size(); ++i) {
    const Rect ri = bounding_rect(plan.rooms[i].polygon);
    for (size_t k = i + 1; k < plan.rooms.size(); ++k) {
      const Rect rk = bounding_rect(plan.rooms[k].polygon);
      if (!ri.overlaps(rk)) continue;
      const Vec2 lo = ri.min.cwiseMax(rk.min), hi = ri.max.cwiseMin(rk.max);
      for (double x = lo.x() + kStep / 2; x < hi.x(); x += kStep)
        for (double z = lo.y() + kStep / 2; z < hi.y(); z += kStep) {
          const Vec2 p(x, z);
          if (contains_with_margin(plan.rooms[i].polygon, p, 1e-3) &&
              contains_with_margin(plan.rooms[k].polygon, p, 1e-3))
            return describe_room(plan, static_cast<int>(i)) + " and " +
                   describe_room(plan, static_cast<int>(k)) + " overlap";
        }
    }
  }
  for (size_t i = 0; i < plan.walls.size(); ++i) {
    const Wall& w = plan.walls[i];
    if (w.length() < 1e-3) return "walls[" + std::to_string(i) + "] has zero length";
    if (w.thickness <= 0 || w.thickness > 0.5)
      return "walls[" + std::to_string(i) + "] thickness must lie in (0, 0.5] m";
    if (w.room_a == w.room_b)
      return "walls[" + std::to_string(i) + "] separates a room from itself";
  }
  for (size_t i = 0; i < plan.doors.size(); ++i) {
    const Door& d = plan.doors[i];
    const Wall& w = plan.walls[d.wall];
    const std::string name = "doors[" + std::to_string(i) + "]";
    if (w.open) return name + " lies on an open wall";
    if (!on_segment(d.center, w.a, w.b, 1e-3)) return name + " is not on its wall";
    if (d.width < 0.5 || d.width > 2.5) return name + " width must lie in [0.5, 2.5] m";
    if (d.height < 1.8 || d.height > plan.wall_height) return name + " height is out of range";
    if ((d.center - w.a).norm() < d.width / 2 - 1e-3 ||
        (d.center - w.b).norm() < d.width / 2 - 1e-3)
      return name + " does not fit on its wall";
  }
  for (size_t i = 0; i < plan.windows.size(); ++i) {
    const Window& win = plan.windows[i];
    const Wall& w = plan.walls[win.wall];
    const std::string name = "windows[" + std::to_string(i) + "]";
    if (!w.exterior()) return name + " is not on an exterior wall";
    if (!on_segment(win.center, w.a, w.b, 1e-3)) return name + " is not on its wall";
    if (win.width <= 0 || win.width > w.length() || win.height <= 0)
      return name + " width must lie in (0, its wall's length] and height be positive";
    if (win.sill_height < 0 || win.sill_height + win.height > plan.wall_height)
      return name + " does not fit between floor and ceiling";
  }
  // Every room must be reachable: at least one doorway or open wall.
  std::vector<int> openings(plan.rooms.size(), 0);
  for (const Door& d : plan.doors) {
    const Wall& w = plan.walls[d.wall];
    ++openings[w.room_a];
    if (!w.exterior()) ++openings[w.room_b];
  }
  for (const Wall& w : plan.walls)
    if (w.open && !w.exterior()) {
      ++openings[w.room_a];
      ++openings[w.room_b];
    }
  for (size_t i = 0; i < plan.rooms.size(); ++i)
    if (openings[i] == 0) return describe_room(plan, static_cast<int>(i)) + " has no doorway";
  return std::nullopt;
}

}  // namespace unscene
