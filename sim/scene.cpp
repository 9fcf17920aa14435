#include "sim/scene.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace unscene {
namespace {

using Vec3f = Eigen::Vector3f;

Eigen::Vector2f planar_uv(const Vec3f& p, const Vec3f& n) {
  const Vec3f a = n.cwiseAbs();
  if (a.y() >= a.x() && a.y() >= a.z()) return {p.x(), p.z()};
  if (a.x() >= a.z()) return {p.z(), p.y()};
  return {p.x(), p.y()};
}

class MeshBuilder {
 public:
  MeshBuilder(Scene& scene) : scene_(scene) {}

  int material(const Material& m, Surface surface) {
    const auto key =
        std::make_tuple(m.kind, m.color.x(), m.color.y(), m.color.z(), static_cast<int>(surface));
    const auto it = lookup_.find(key);
    if (it != lookup_.end()) return it->second;
    const int id = static_cast<int>(scene_.materials.size());
    scene_.materials.push_back({m, surface});
    lookup_.emplace(key, id);
    return id;
  }

  // A planar polygon face given counter-clockwise around `normal`.
  void face(const std::vector<Vec3f>& corners, const Vec3f& normal, int material, int room) {
    Mesh& m = scene_.mesh;
    const auto base = static_cast<uint32_t>(m.positions.size());
    for (const Vec3f& p : corners) {
      m.positions.push_back(p);
      m.normals.push_back(normal);
      m.uvs.push_back(planar_uv(p, normal));
    }
    for (uint32_t i = 1; i + 1 < corners.size(); ++i) {
      m.indices.insert(m.indices.end(), {base, base + i, base + i + 1});
      m.triangle_material.push_back(material);
      m.triangle_room.push_back(room);
    }
  }

  // An axis-aligned box; its side faces look into `room`.
  void box(const Vec3f& lo, const Vec3f& hi, int material, int room) {
    const float x0 = lo.x(), y0 = lo.y(), z0 = lo.z(), x1 = hi.x(), y1 = hi.y(), z1 = hi.z();
    face({{x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1}, {x1, y1, z0}}, {0, 1, 0}, material, room);
    face({{x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1}}, {0, -1, 0}, material, room);
    face({{x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1}}, {1, 0, 0}, material, room);
    face({{x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1}, {x0, y1, z0}}, {-1, 0, 0}, material, room);
    face({{x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}}, {0, 0, 1}, material, room);
    face({{x0, y0, z0}, {x0, y1, z0}, {x1, y1, z0}, {x1, y0, z0}}, {0, 0, -1}, material, room);
  }

  // A slab of wall from s0 to s1 along the centre line a->b, between heights y0 and y1.
  // Its two long faces take the material and room of their own side.
  void wall_piece(const Vec2& a, const Vec2& dir, double s0, double s1, double thickness, double y0,
                  double y1, const std::array<int, 2>& side_material,
                  const std::array<int, 2>& side_room) {
    const Vec2 left(-dir.y(), dir.x());
    const double h = thickness / 2;
    auto at = [&](double s, double offset, double y) {
      const Vec2 p = a + s * dir + offset * left;
      return Vec3f(static_cast<float>(p.x()), static_cast<float>(y), static_cast<float>(p.y()));
    };
    const Vec3f nl(static_cast<float>(left.x()), 0, static_cast<float>(left.y()));
    const Vec3f nd(static_cast<float>(dir.x()), 0, static_cast<float>(dir.y()));
    // Left face (normal +left), right face (normal -left).
    face({at(s1, h, y0), at(s1, h, y1), at(s0, h, y1), at(s0, h, y0)}, nl, side_material[0],
         side_room[0]);
    face({at(s0, -h, y0), at(s0, -h, y1), at(s1, -h, y1), at(s1, -h, y0)}, -nl, side_material[1],
         side_room[1]);
    // Ends, top and bottom belong to the left side's finish.
    face({at(s1, -h, y0), at(s1, -h, y1), at(s1, h, y1), at(s1, h, y0)}, nd, side_material[0],
         side_room[0]);
    face({at(s0, h, y0), at(s0, h, y1), at(s0, -h, y1), at(s0, -h, y0)}, -nd, side_material[0],
         side_room[0]);
    face({at(s0, h, y1), at(s1, h, y1), at(s1, -h, y1), at(s0, -h, y1)}, {0, 1, 0},
         side_material[0], side_room[0]);
    face({at(s0, -h, y0), at(s1, -h, y0), at(s1, h, y0), at(s0, h, y0)}, {0, -1, 0},
         side_material[0], side_room[0]);
  }

 private:
  Scene& scene_;
  std::map<std::tuple<std::string, double, double, double, int>, int> lookup_;
};

const Material kCeilingMaterial{"paint", Vec3(0.96, 0.96, 0.95)};
const Material kGroundMaterial{"carpet", Vec3(0.42, 0.55, 0.30)};
const Material kExteriorMaterial{"stone", Vec3(0.70, 0.66, 0.60)};
const Material kMattress{"fabric", Vec3(0.93, 0.93, 0.92)};
const Material kDarkMetal{"metal", Vec3(0.12, 0.12, 0.13)};
const Material kScreen{"plastic", Vec3(0.04, 0.04, 0.05)};

void build_floors_and_ceilings(const HousePlan& plan, MeshBuilder& b) {
  const int ceiling = b.material(kCeilingMaterial, Surface::ceiling);
  const float top = static_cast<float>(plan.wall_height);
  for (size_t r = 0; r < plan.rooms.size(); ++r) {
    const Room& room = plan.rooms[r];
    const int floor = b.material(room.floor, Surface::floor);
    const std::vector<int> tris = triangulate(room.polygon);
    for (size_t t = 0; t + 2 < tris.size(); t += 3) {
      const Vec2 &p = room.polygon[tris[t]], &q = room.polygon[tris[t + 1]],
                 &s = room.polygon[tris[t + 2]];
      auto v = [](const Vec2& xz, float y) {
        return Vec3f(static_cast<float>(xz.x()), y, static_cast<float>(xz.y()));
      };
      // Counter-clockwise in (x, z) faces down; reversed it faces up.
      b.face({v(p, 0), v(s, 0), v(q, 0)}, {0, 1, 0}, floor, static_cast<int>(r));
      b.face({v(p, top), v(q, top), v(s, top)}, {0, -1, 0}, ceiling, static_cast<int>(r));
    }
  }
}

// A lawn around the house, 2 cm below its floor so that they never fight for depth.
void build_ground(const HousePlan& plan, MeshBuilder& b) {
  const Rect r = bounding_rect(plan.footprint).inflated(30);
  const float y = -0.02f;
  const float x0 = static_cast<float>(r.min.x()), x1 = static_cast<float>(r.max.x());
  const float z0 = static_cast<float>(r.min.y()), z1 = static_cast<float>(r.max.y());
  b.face({{x0, y, z0}, {x0, y, z1}, {x1, y, z1}, {x1, y, z0}}, {0, 1, 0},
         b.material(kGroundMaterial, Surface::ground), kOutside);
}

void build_walls(const HousePlan& plan, MeshBuilder& b) {
  const int exterior = b.material(kExteriorMaterial, Surface::wall);
  for (size_t i = 0; i < plan.walls.size(); ++i) {
    const Wall& w = plan.walls[i];
    if (w.open) continue;
    const double length = w.length();
    const Vec2 dir = (w.b - w.a) / length;
    const Vec2 left(-dir.y(), dir.x());
    const Vec2 mid = 0.5 * (w.a + w.b);
    const bool a_on_left = contains(plan.rooms[w.room_a].polygon, mid + 0.01 * left);
    const int left_room = a_on_left ? w.room_a : w.room_b;
    const int right_room = a_on_left ? w.room_b : w.room_a;
    auto finish = [&](int room) {
      return room == kOutside ? exterior : b.material(plan.rooms[room].wall, Surface::wall);
    };
    const std::array<int, 2> materials = {finish(left_room), finish(right_room)};
    const std::array<int, 2> rooms = {left_room, right_room};

    struct Opening {
      double s0, s1, bottom, top;
    };
    std::vector<Opening> openings;
    for (const Door& d : plan.doors)
      if (d.wall == static_cast<int>(i)) {
        const double s = (d.center - w.a).dot(dir);
        openings.push_back({s - d.width / 2, s + d.width / 2, 0.0, d.height});
      }
    for (const Window& win : plan.windows)
      if (win.wall == static_cast<int>(i)) {
        const double s = (win.center - w.a).dot(dir);
        openings.push_back(
            {s - win.width / 2, s + win.width / 2, win.sill_height, win.sill_height + win.height});
      }
    std::sort(openings.begin(), openings.end(),
              [](const Opening& x, const Opening& y) { return x.s0 < y.s0; });
    // Solid wall runs past both ends by half its thickness, closing the corners.
    double s = -w.thickness / 2;
    const double height = plan.wall_height;
    for (const Opening& o : openings) {
      if (o.s0 > s) b.wall_piece(w.a, dir, s, o.s0, w.thickness, 0, height, materials, rooms);
      if (o.bottom > 0)
        b.wall_piece(w.a, dir, o.s0, o.s1, w.thickness, 0, o.bottom, materials, rooms);
      if (o.top < height)
        b.wall_piece(w.a, dir, o.s0, o.s1, w.thickness, o.top, height, materials, rooms);
      s = std::max(s, o.s1);
    }
    const double end = length + w.thickness / 2;
    if (end > s) b.wall_piece(w.a, dir, s, end, w.thickness, 0, height, materials, rooms);
  }
}

// One piece of furniture from boxes in its own frame: u across its width (-W/2..W/2),
// v from back (-D/2) to front (+D/2), y up.
struct Part {
  double u0, u1, v0, v1, y0, y1;
  const Material* material;  // nullptr: the piece's own material
};

std::vector<Part> parts_of(const Furniture& f, double W, double D) {
  const double H = f.size.y();
  const double w = W / 2, d = D / 2;
  auto legs = [&](double top, double inset, double leg) {
    std::vector<Part> out;
    for (double su : {-1.0, 1.0})
      for (double sv : {-1.0, 1.0}) {
        const double cu = su * (w - inset - leg / 2), cv = sv * (d - inset - leg / 2);
        out.push_back({cu - leg / 2, cu + leg / 2, cv - leg / 2, cv + leg / 2, 0, top, nullptr});
      }
    return out;
  };
  if (f.kind == "bed")
    return {{-w, w, -d, d, 0.0, 0.3, nullptr},
            {-w + 0.03, w - 0.03, -d + 0.06, d - 0.02, 0.3, H, &kMattress},
            {-w, w, -d, -d + 0.06, 0.0, 1.0, nullptr}};
  if (f.kind == "sofa" || f.kind == "armchair")
    return {{-w, w, -d, d, 0.0, 0.45, nullptr},
            {-w, w, -d, -d + 0.2, 0.45, H, nullptr},
            {-w, -w + 0.15, -d + 0.2, d, 0.45, 0.65, nullptr},
            {w - 0.15, w, -d + 0.2, d, 0.45, 0.65, nullptr}};
  if (f.kind == "dining_table" || f.kind == "desk" || f.kind == "coffee_table") {
    std::vector<Part> out = legs(H - 0.04, 0.04, 0.06);
    out.push_back({-w, w, -d, d, H - 0.04, H, nullptr});
    return out;
  }
  if (f.kind == "chair") {
    std::vector<Part> out = legs(0.45, 0.02, 0.04);
    out.push_back({-w, w, -d, d, 0.43, 0.47, nullptr});
    out.push_back({-w, w, -d, -d + 0.04, 0.47, H, nullptr});
    return out;
  }
  if (f.kind == "tv_stand")
    return {{-w, w, -d, d, 0.0, H, nullptr}, {-0.4 * W, 0.4 * W, -0.05, 0.0, H, H + 0.6, &kScreen}};
  if (f.kind == "toilet")
    return {{-w + 0.05, w - 0.05, -d + 0.2, d, 0.0, 0.42, nullptr},
            {-w, w, -d, -d + 0.2, 0.0, H, nullptr}};
  if (f.kind == "bathtub")
    return {{-w, w, -d, d, 0.0, 0.1, nullptr},
            {-w, w, -d, -d + 0.08, 0.1, H, nullptr},
            {-w, w, d - 0.08, d, 0.1, H, nullptr},
            {-w, -w + 0.08, -d, d, 0.1, H, nullptr},
            {w - 0.08, w, -d, d, 0.1, H, nullptr}};
  if (f.kind == "coat_rack")
    return {{-0.03, 0.03, -0.03, 0.03, 0.0, H, &kDarkMetal},
            {-w, w, -d, d, 0.0, 0.03, &kDarkMetal}};
  return {{-w, w, -d, d, 0.0, H, nullptr}};
}

void build_furniture(const HousePlan& plan, MeshBuilder& b) {
  for (const Furniture& f : plan.furniture) {
    const Rect fp = f.footprint();
    const double yaw = f.facing_deg * M_PI / 180.0;
    const Vec2 front(std::round(-std::sin(yaw)), std::round(-std::cos(yaw)));
    const Vec2 across(-front.y(), front.x());
    const bool depth_along_x = std::abs(front.x()) > 0.5;
    const double D = depth_along_x ? fp.width() : fp.depth();
    const double W = depth_along_x ? fp.depth() : fp.width();
    const int own = b.material(f.material, Surface::furniture);
    for (const Part& p : parts_of(f, W, D)) {
      const Vec2 c0 = fp.center() + p.u0 * across + p.v0 * front;
      const Vec2 c1 = fp.center() + p.u1 * across + p.v1 * front;
      const Vec3f lo(static_cast<float>(std::min(c0.x(), c1.x())), static_cast<float>(p.y0),
                     static_cast<float>(std::min(c0.y(), c1.y())));
      const Vec3f hi(static_cast<float>(std::max(c0.x(), c1.x())), static_cast<float>(p.y1),
                     static_cast<float>(std::max(c0.y(), c1.y())));
      const int material = p.material ? b.material(*p.material, Surface::furniture) : own;
      b.box(lo, hi, material, f.room);
    }
  }
}

}  // namespace

std::optional<int> Scene::room_at(const Vec2& xz, double margin) const {
  for (size_t i = 0; i < plan.rooms.size(); ++i)
    if (contains_with_margin(plan.rooms[i].polygon, xz, margin)) return static_cast<int>(i);
  return std::nullopt;
}

bool Scene::in_room_of_type(const Vec3& p, RoomType type, double margin) const {
  const Vec2 xz(p.x(), p.z());
  for (const Room& room : plan.rooms)
    if (room.type == type && contains_with_margin(room.polygon, xz, margin)) return true;
  return false;
}

Scene build_scene(const HousePlan& plan) {
  Scene scene;
  scene.plan = plan;
  MeshBuilder builder(scene);
  build_floors_and_ceilings(plan, builder);
  build_walls(plan, builder);
  build_furniture(plan, builder);
  build_ground(plan, builder);
  return scene;
}

}  // namespace unscene
