#include "sim/mp3d_scene.h"

#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <tuple>

#include "sim/error.h"
#include "sim/habitat_navmesh.h"
#include "sim/io.h"
#include "sim/log.h"
#include "sim/scene_glb.h"

namespace unscene {
namespace fs = std::filesystem;
namespace {

using Vec3f = Eigen::Vector3f;

// Habitat (x, y, z) is MP3D (x, z, -y): MP3D (x, y, z) is Habitat (x, -z, y) and back.
Vec3 habitat_to_mp3d(const Vec3& h) { return {h.x(), -h.z(), h.y()}; }
Vec3 mp3d_to_habitat(const Vec3& m) { return {m.x(), m.z(), -m.y()}; }

// An axis-aligned box of ours (floor rectangle and a height range) in MP3D's frame.
Mp3dBox mp3d_box(const Rect& r, double y0, double y1) {
  const Vec3 a = habitat_to_mp3d({r.min.x(), y0, r.min.y()});
  const Vec3 b = habitat_to_mp3d({r.max.x(), y1, r.max.y()});
  return {a.cwiseMin(b), a.cwiseMax(b)};
}

// A point well inside the polygon, for panoramas: the centroid of its largest ear.
Vec2 inner_point(const Polygon& polygon) {
  const std::vector<int> tris = triangulate(polygon);
  Vec2 best = polygon.front();
  double best_area = -1;
  for (size_t t = 0; t + 2 < tris.size(); t += 3) {
    const Vec2 &a = polygon[tris[t]], &b = polygon[tris[t + 1]], &c = polygon[tris[t + 2]];
    const double area = std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    if (area > best_area) best_area = area, best = (a + b + c) / 3;
  }
  return best;
}

}  // namespace

std::optional<HabitatScenePaths> find_habitat_scene(const fs::path& path) {
  std::error_code ec;
  HabitatScenePaths out;
  fs::path dir;
  if (fs::is_regular_file(path, ec) && path.extension() == ".glb") {
    dir = path.parent_path();
    out.name = path.stem().string();
    out.glb = path;
  } else if (fs::is_directory(path, ec)) {
    dir = path;
    // A folder of our plans (which `houses --glb` fills with glbs too) is no scene.
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      const std::string name = entry.path().filename().string();
      if (name.size() > 11 && name.compare(name.size() - 11, 11, ".house.json") == 0)
        return std::nullopt;
    }
    const std::string folder =
        path.filename().empty() ? path.parent_path().filename().string() : path.filename().string();
    if (fs::is_regular_file(path / (folder + ".glb"), ec)) {
      out.name = folder;
    } else {
      // A folder whose glb is named otherwise (HM3D's `<hash>.basis.glb`) is a scene when it
      // holds one .house, or else one glb that is not a semantic mesh; the loader then names
      // whatever is missing.
      std::vector<std::string> houses, glbs;
      for (const auto& entry : fs::directory_iterator(path, ec)) {
        const std::string stem = entry.path().stem().string();
        if (entry.path().extension() == ".house") houses.push_back(stem);
        if (entry.path().extension() == ".glb" && stem.find("semantic") == std::string::npos)
          glbs.push_back(stem);
      }
      if (houses.size() == 1)
        out.name = houses.front();
      else if (houses.empty() && glbs.size() == 1)
        out.name = glbs.front();
      else
        return std::nullopt;
    }
    out.glb = dir / (out.name + ".glb");
  } else {
    return std::nullopt;
  }
  out.house = dir / (out.name + ".house");
  if (fs::is_regular_file(dir / (out.name + ".navmesh"), ec))
    out.navmesh = dir / (out.name + ".navmesh");
  return out;
}

Mp3dHouse mp3d_house_of(const HousePlan& plan) {
  Mp3dHouse h;
  h.name = plan.id;
  h.label = std::string(name_of(plan.split));
  const double top = plan.wall_height;
  const Rect site = bounding_rect(plan.footprint);
  h.box = mp3d_box(site, 0, top);
  const Vec3 centre = habitat_to_mp3d({site.center().x(), 0, site.center().y()});
  h.levels.push_back({static_cast<int>(plan.rooms.size()), "-", centre, h.box});
  for (size_t r = 0; r < plan.rooms.size(); ++r) {
    const Room& room = plan.rooms[r];
    const Rect box = bounding_rect(room.polygon);
    const Vec2 inside = inner_point(room.polygon);
    const Vec3 at = habitat_to_mp3d({inside.x(), 0, inside.y()});
    h.regions.push_back({0, mp3d_label_of(room.type), at, mp3d_box(box, 0, top), top});
    h.surfaces.push_back({static_cast<int>(r), "floor", at, Vec3::UnitZ(), mp3d_box(box, 0, 0)});
    // Counter-clockwise in our (x, z) is clockwise in MP3D's (x, y = -z): reverse.
    for (auto p = room.polygon.rbegin(); p != room.polygon.rend(); ++p)
      h.vertices.push_back(
          {static_cast<int>(r), "-", habitat_to_mp3d({p->x(), 0, p->y()}), Vec3::UnitZ()});
    char name[40];
    std::snprintf(name, sizeof name, "%016llx%016llx", static_cast<unsigned long long>(plan.seed),
                  static_cast<unsigned long long>(r + 1));
    h.panoramas.push_back(
        {name, static_cast<int>(r), habitat_to_mp3d({inside.x(), 1.5, inside.y()})});
  }
  // Portals: every doorway, and every open wall between two parts of one open space.
  auto portal = [&](const Wall& w, const Vec2& centre, double width, double height,
                    const std::string& label) {
    const Vec2 dir = (w.b - w.a) / w.length(), across(-dir.y(), dir.x());
    const Vec2 half = 0.5 * width * dir.cwiseAbs() + 0.5 * w.thickness * across.cwiseAbs();
    h.portals.push_back(
        {w.room_a, w.room_b, label, mp3d_box({centre - half, centre + half}, 0, height)});
  };
  for (const Door& d : plan.doors) portal(plan.walls[d.wall], d.center, d.width, d.height, "door");
  for (const Wall& w : plan.walls)
    if (w.open) portal(w, 0.5 * (w.a + w.b), w.length(), top, "opening");
  return h;
}

void export_mp3d_scene(const House& house, const fs::path& out_dir) {
  const std::string& id = house.plan().id;
  const fs::path dir = out_dir / id;
  make_directories(dir);
  write_glb(house.scene, dir / (id + ".glb"), GlbFrame::z_up);
  save_mp3d_house(mp3d_house_of(house.plan()), dir / (id + ".house"));
  save_habitat_navmesh(house.navmesh, NavMeshSettings{}, dir / (id + ".navmesh"));
}

namespace {

// The level-0 regions in Habitat's frame: polygon (counter-clockwise in x, z), type (nullopt:
// not a room), floor and ceiling heights.
struct Region {
  Polygon polygon;
  Rect box;  // the polygon's, for a cheap first test
  std::optional<RoomType> type;
  double floor_y = 0;
  double ceiling_y = 0;
};

std::vector<Region> level0_regions(const Mp3dHouse& h, const std::string& source) {
  std::vector<Region> out;
  for (size_t i = 0; i < h.regions.size(); ++i) {
    const Mp3dRegion& g = h.regions[i];
    if (!(g.level == 0 || (h.levels.empty() && g.level == -1))) continue;
    Region region;
    for (const Vec2& p : h.region_polygon(static_cast<int>(i))) {
      const Vec3 q = mp3d_to_habitat({p.x(), p.y(), 0});
      region.polygon.emplace_back(q.x(), q.z());
    }
    if (region.polygon.empty()) {
      // No floor polygon: the region's box.
      const Vec3 a = mp3d_to_habitat(g.box.lo), b = mp3d_to_habitat(g.box.hi);
      const Vec2 lo(std::min(a.x(), b.x()), std::min(a.z(), b.z()));
      const Vec2 hi(std::max(a.x(), b.x()), std::max(a.z(), b.z()));
      region.polygon = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
    }
    if (signed_area(region.polygon) < 0) std::reverse(region.polygon.begin(), region.polygon.end());
    if (std::abs(signed_area(region.polygon)) < 0.05) {
      log(Module::sim).warn("{}: region {} has no floor area; skipped", source, i);
      continue;
    }
    region.box = bounding_rect(region.polygon);
    region.type = room_type_of_mp3d_label(g.label);
    region.floor_y = g.box.lo.z();
    region.ceiling_y = g.box.lo.z() + (g.height > 0 ? g.height : g.box.hi.z() - g.box.lo.z());
    out.push_back(std::move(region));
  }
  return out;
}

// A node's local transform.
Eigen::Matrix4d node_matrix(const tinygltf::Node& n) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (n.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = n.matrix[4 * c + r];
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (n.translation.size() == 3)
    t.translate(Vec3(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4)
    t.rotate(Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]));
  if (n.scale.size() == 3) t.scale(Vec3(n.scale[0], n.scale[1], n.scale[2]));
  return t.matrix();
}

// Reads accessor element `i` as up to 4 doubles.
class AccessorView {
 public:
  AccessorView(const tinygltf::Model& model, int index, const std::string& source) {
    if (index < 0 || index >= static_cast<int>(model.accessors.size()))
      throw Error(source + ": glTF accessor " + std::to_string(index) + " does not exist");
    a_ = &model.accessors[index];
    if (a_->bufferView < 0 || a_->bufferView >= static_cast<int>(model.bufferViews.size()))
      throw Error(source + ": glTF accessor " + std::to_string(index) + " has no buffer view");
    const tinygltf::BufferView& v = model.bufferViews[a_->bufferView];
    const tinygltf::Buffer& b = model.buffers.at(v.buffer);
    components_ = tinygltf::GetNumComponentsInType(a_->type);
    size_ = tinygltf::GetComponentSizeInBytes(a_->componentType);
    if (components_ <= 0 || size_ <= 0)
      throw Error(source + ": glTF accessor " + std::to_string(index) + " has an unknown type");
    stride_ = a_->ByteStride(v);
    data_ = b.data.data() + v.byteOffset + a_->byteOffset;
    const size_t end = v.byteOffset + a_->byteOffset +
                       (a_->count ? (a_->count - 1) * stride_ + components_ * size_ : 0);
    if (stride_ <= 0 || end > b.data.size())
      throw Error(source + ": glTF accessor " + std::to_string(index) + " runs past its buffer");
  }
  size_t count() const { return a_->count; }
  double get(size_t i, int c) const {
    const unsigned char* p = data_ + i * stride_ + c * size_;
    switch (a_->componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float f;
        std::memcpy(&f, p, 4);
        return f;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t u;
        std::memcpy(&u, p, 4);
        return u;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t u;
        std::memcpy(&u, p, 2);
        return a_->normalized ? u / 65535.0 : u;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return a_->normalized ? *p / 255.0 : *p;
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t s;
        std::memcpy(&s, p, 2);
        return s;
      }
      case TINYGLTF_COMPONENT_TYPE_BYTE: return static_cast<int8_t>(*p);
      default: return 0;
    }
  }
  int components() const { return components_; }

 private:
  const tinygltf::Accessor* a_ = nullptr;
  const unsigned char* data_ = nullptr;
  int components_ = 0, size_ = 0, stride_ = 0;
};

bool known_texture_kind(const std::string& kind) {
  for (const char* k : {"paint", "tile", "wood", "carpet", "stone", "wallpaper", "fabric", "metal",
                        "plastic", "porcelain", "glass"})
    if (kind == k) return true;
  return false;
}

double srgb_to_linear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// The linear colour of a texture at uv (repeat wrapping), or nullopt without a usable image.
std::optional<Vec3> texel(const tinygltf::Model& model, int texture, double u, double v) {
  if (texture < 0 || texture >= static_cast<int>(model.textures.size())) return std::nullopt;
  const int source = model.textures[texture].source;
  if (source < 0 || source >= static_cast<int>(model.images.size())) return std::nullopt;
  const tinygltf::Image& img = model.images[source];
  if (img.width <= 0 || img.height <= 0 || img.bits != 8 || img.component < 3 ||
      img.image.size() < static_cast<size_t>(img.width) * img.height * img.component)
    return std::nullopt;
  u -= std::floor(u), v -= std::floor(v);
  const int x = std::min(img.width - 1, static_cast<int>(u * img.width));
  const int y = std::min(img.height - 1, static_cast<int>(v * img.height));
  const unsigned char* p = &img.image[(static_cast<size_t>(y) * img.width + x) * img.component];
  return Vec3(srgb_to_linear(p[0] / 255.0), srgb_to_linear(p[1] / 255.0),
              srgb_to_linear(p[2] / 255.0));
}

Eigen::Vector2f planar_uv(const Vec3f& p, const Vec3f& n) {
  const Vec3f a = n.cwiseAbs();
  if (a.y() >= a.x() && a.y() >= a.z()) return {p.x(), p.z()};
  if (a.x() >= a.z()) return {p.z(), p.y()};
  return {p.x(), p.y()};
}

// One triangle of the glb in Habitat's frame, with its colour and texture kind.
struct Triangle {
  std::array<Vec3, 3> p;
  std::optional<Vec3> normal;  // the file's normal at the first corner, for flat shading
  std::string kind;
  Vec3 color;
};

std::vector<Triangle> read_glb_triangles(const fs::path& path) {
  const std::string source = path.string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error(source + ": missing (the scene's mesh)");
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string error, warning;
  if (!loader.LoadBinaryFromFile(&model, &error, &warning, source)) {
    const std::string why = error.substr(0, error.find('\n'));
    throw Error(source + ": not a glTF binary tinygltf can read" + (why.empty() ? "" : ": " + why));
  }
  std::vector<Triangle> out;
  // Z-up file to Habitat's Y-up frame.
  Eigen::Matrix4d to_habitat = Eigen::Matrix4d::Zero();
  to_habitat(0, 0) = 1, to_habitat(1, 2) = 1, to_habitat(2, 1) = -1, to_habitat(3, 3) = 1;

  std::function<void(int, const Eigen::Matrix4d&, int)> visit =
      [&](int n, const Eigen::Matrix4d& parent, int depth) {
        if (n < 0 || n >= static_cast<int>(model.nodes.size()) || depth > 64)
          throw Error(source + ": glTF node " + std::to_string(n) +
                      " does not exist or nests too deep");
        const tinygltf::Node& node = model.nodes[n];
        const Eigen::Matrix4d m = parent * node_matrix(node);
        if (node.mesh >= 0) {
          if (node.mesh >= static_cast<int>(model.meshes.size()))
            throw Error(source + ": glTF mesh " + std::to_string(node.mesh) + " does not exist");
          for (const tinygltf::Primitive& prim : model.meshes[node.mesh].primitives) {
            if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
            const auto pos = prim.attributes.find("POSITION");
            if (pos == prim.attributes.end()) continue;
            const AccessorView positions(model, pos->second, source);
            std::optional<AccessorView> uvs, normals;
            if (const auto nm = prim.attributes.find("NORMAL"); nm != prim.attributes.end())
              normals.emplace(model, nm->second, source);
            if (const auto uv = prim.attributes.find("TEXCOORD_0"); uv != prim.attributes.end())
              uvs.emplace(model, uv->second, source);
            std::string kind = "paint";
            Vec3 factor = Vec3::Ones();
            int texture = -1;
            if (prim.material >= 0 && prim.material < static_cast<int>(model.materials.size())) {
              const tinygltf::Material& mat = model.materials[prim.material];
              if (known_texture_kind(mat.name)) kind = mat.name;
              const auto& f = mat.pbrMetallicRoughness.baseColorFactor;
              if (f.size() >= 3) factor = Vec3(f[0], f[1], f[2]);
              texture = mat.pbrMetallicRoughness.baseColorTexture.index;
            }
            std::vector<uint32_t> index;
            if (prim.indices >= 0) {
              const AccessorView ids(model, prim.indices, source);
              for (size_t i = 0; i < ids.count(); ++i)
                index.push_back(static_cast<uint32_t>(ids.get(i, 0)));
            } else {
              for (size_t i = 0; i < positions.count(); ++i)
                index.push_back(static_cast<uint32_t>(i));
            }
            for (size_t t = 0; t + 2 < index.size(); t += 3) {
              Triangle tri{{}, std::nullopt, kind, factor};
              Eigen::Vector2d uv_sum = Eigen::Vector2d::Zero();
              for (int k = 0; k < 3; ++k) {
                const uint32_t v = index[t + k];
                if (v >= positions.count())
                  throw Error(source + ": glTF index " + std::to_string(v) + " past the " +
                              std::to_string(positions.count()) + " vertices");
                const Eigen::Vector4d local(positions.get(v, 0), positions.get(v, 1),
                                            positions.get(v, 2), 1);
                tri.p[k] = (to_habitat * m * local).head<3>();
                if (uvs && v < uvs->count())
                  uv_sum += Eigen::Vector2d(uvs->get(v, 0), uvs->get(v, 1));
                if (k == 0 && normals && v < normals->count()) {
                  const Eigen::Vector4d n(normals->get(v, 0), normals->get(v, 1),
                                          normals->get(v, 2), 0);
                  const Vec3 world = (to_habitat * m * n).head<3>();
                  if (world.norm() > 1e-9) tri.normal = world.normalized();
                }
              }
              if (uvs)
                if (const auto c = texel(model, texture, uv_sum.x() / 3, uv_sum.y() / 3))
                  tri.color = factor.cwiseProduct(*c);
              out.push_back(std::move(tri));
            }
          }
        }
        for (int child : node.children) visit(child, m, depth + 1);
      };
  const int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (scene < static_cast<int>(model.scenes.size())) {
    for (int n : model.scenes[scene].nodes) visit(n, Eigen::Matrix4d::Identity(), 0);
  } else {
    std::vector<bool> child(model.nodes.size(), false);
    for (const tinygltf::Node& node : model.nodes)
      for (int c : node.children)
        if (c >= 0 && c < static_cast<int>(child.size())) child[c] = true;
    for (size_t n = 0; n < model.nodes.size(); ++n)
      if (!child[n]) visit(static_cast<int>(n), Eigen::Matrix4d::Identity(), 0);
  }
  if (out.empty()) throw Error(source + ": the glb has no triangles");
  return out;
}

bool near_region(const Region& region, const Vec2& p, double tolerance) {
  if (!region.box.inflated(tolerance).contains(p)) return false;
  return contains(region.polygon, p) || distance_to_boundary(region.polygon, p) <= tolerance;
}

}  // namespace

Scene load_habitat_scene(const HabitatScenePaths& paths) {
  std::error_code ec;
  if (!fs::is_regular_file(paths.house, ec))
    throw Error(paths.house.string() + ": missing (the scene's MP3D region annotations)");
  const Mp3dHouse annotations = load_mp3d_house(paths.house);
  const std::vector<Region> regions = level0_regions(annotations, paths.house.string());
  Scene scene;
  HousePlan& plan = scene.plan;
  plan.id = paths.name;
  plan.split = parse_split(annotations.label).value_or(Split::train);
  plan.shape = "scan";
  std::vector<int> region_room(regions.size(), kOutside);
  double floor_y = std::numeric_limits<double>::infinity(), ceiling = 0;
  Rect site{Vec2::Constant(1e30), Vec2::Constant(-1e30)};
  for (size_t i = 0; i < regions.size(); ++i) {
    floor_y = std::min(floor_y, regions[i].floor_y);
    ceiling = std::max(ceiling, regions[i].ceiling_y - regions[i].floor_y);
    if (!regions[i].type) continue;
    region_room[i] = static_cast<int>(plan.rooms.size());
    Room room;
    room.type = *regions[i].type;
    room.polygon = regions[i].polygon;
    plan.rooms.push_back(room);
    const Rect r = bounding_rect(room.polygon);
    site = {site.min.cwiseMin(r.min), site.max.cwiseMax(r.max)};
  }
  if (plan.rooms.empty())
    throw Error(paths.house.string() + ": no level-0 region is a room (labels a, b, d, k, l, ...)");
  plan.wall_height = ceiling;
  plan.footprint = {site.min, {site.max.x(), site.min.y()}, site.max, {site.min.x(), site.max.y()}};

  // Surfaces from the geometry: floors face up at the level's floor inside a region, the
  // ground faces up there outside every region, ceilings face down at a region's top.
  std::map<std::tuple<std::string, int, int, int, int>, int> materials;
  auto material = [&](const std::string& kind, const Vec3& color, Surface surface) {
    const auto q = [](double c) {
      return static_cast<int>(std::lround(std::clamp(c, 0.0, 1.0) * 63));
    };
    const auto key =
        std::make_tuple(kind, q(color.x()), q(color.y()), q(color.z()), static_cast<int>(surface));
    const auto it = materials.find(key);
    if (it != materials.end()) return it->second;
    const int id = static_cast<int>(scene.materials.size());
    scene.materials.push_back({{kind, color.cwiseMax(0.0).cwiseMin(1.0)}, surface});
    materials.emplace(key, id);
    return id;
  };
  // Floors within this height of the level's floor; a bathtub's bottom (0.1 m up) is not one.
  constexpr double kFloorTolerance = 0.08;
  const double tolerance = 0.05;
  auto region_at = [&](const Vec2& p) -> int {
    for (size_t i = 0; i < regions.size(); ++i)
      if (regions[i].box.contains(p) && contains(regions[i].polygon, p)) return static_cast<int>(i);
    return -1;
  };
  Mesh& mesh = scene.mesh;
  for (const Triangle& tri : read_glb_triangles(paths.glb)) {
    Vec3 n = (tri.p[1] - tri.p[0]).cross(tri.p[2] - tri.p[0]);
    if (n.norm() < 1e-12) continue;
    n.normalize();
    // A face wound against its stored normal faces the way the normal says.
    if (tri.normal && tri.normal->dot(n) < -0.5) n = -n;
    const Vec3 c = (tri.p[0] + tri.p[1] + tri.p[2]) / 3;
    const Vec2 cxz(c.x(), c.z());
    Surface surface = std::abs(n.y()) > 0.9 ? Surface::furniture : Surface::wall;
    int room = kOutside;
    if (n.y() > 0.9 && std::abs(c.y() - floor_y) <= kFloorTolerance) {
      bool inside = true;
      for (const Vec3& p : tri.p) {
        bool near = false;
        for (const Region& r : regions) near = near || near_region(r, {p.x(), p.z()}, tolerance);
        inside = inside && near;
      }
      surface = inside ? Surface::floor : Surface::ground;
    } else if (n.y() < -0.9) {
      const int g = region_at(cxz);
      if (g >= 0 && c.y() >= regions[g].ceiling_y - 0.1) surface = Surface::ceiling;
    }
    if (surface != Surface::ground) {
      // The room the face looks into: a little way along its normal.
      const Vec2 probe = std::abs(n.y()) > 0.9 ? cxz : cxz + 0.05 * Vec2(n.x(), n.z()).normalized();
      const int g = region_at(probe);
      if (g >= 0) room = region_room[g];
    }
    const int m = material(tri.kind, tri.color, surface);
    // Shading keeps the file's normal where it agrees with the face's side.
    const Vec3f nf = (tri.normal && tri.normal->dot(n) > 0.5 ? *tri.normal : n).cast<float>();
    const auto base = static_cast<uint32_t>(mesh.positions.size());
    for (const Vec3& p : tri.p) {
      const Vec3f pf = p.cast<float>();
      mesh.positions.push_back(pf);
      mesh.normals.push_back(nf);
      mesh.uvs.push_back(planar_uv(pf, nf));
    }
    mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2});
    mesh.triangle_material.push_back(m);
    mesh.triangle_room.push_back(room);
  }
  return scene;
}

std::optional<std::pair<double, double>> level0_heights(const Mp3dHouse& house) {
  double floor0 = std::numeric_limits<double>::infinity();
  for (const Mp3dRegion& r : house.regions)
    if (r.level == 0) floor0 = std::min(floor0, r.box.lo.z());
  if (!std::isfinite(floor0)) return std::nullopt;
  // Floors of other levels at least a storey (1 m) away bound level 0's band.
  double above = std::numeric_limits<double>::infinity();
  double below = -std::numeric_limits<double>::infinity();
  for (const Mp3dRegion& r : house.regions) {
    if (r.level == 0) continue;
    if (r.box.lo.z() > floor0 + 1) above = std::min(above, r.box.lo.z());
    if (r.box.lo.z() < floor0 - 1) below = std::max(below, r.box.lo.z());
  }
  if (!std::isfinite(above) && !std::isfinite(below)) return std::nullopt;
  return std::make_pair(std::isfinite(below) ? below + 0.5 : floor0 - 0.5,
                        std::isfinite(above) ? above - 0.5 : floor0 + 1e3);
}

std::unique_ptr<House> load_habitat_house(const HabitatScenePaths& paths) {
  Scene scene = load_habitat_scene(paths);
  std::optional<NavMesh> navmesh;
  if (!paths.navmesh.empty()) {
    navmesh = load_habitat_navmesh(paths.navmesh);
    if (const auto band = level0_heights(load_mp3d_house(paths.house))) {
      navmesh->keep_heights(band->first, band->second);
      if (navmesh->island_count() == 0)
        throw Error(paths.navmesh.string() + ": no navigable polygon on level 0 of " +
                    paths.house.string());
    }
  }
  return House::from_scene(std::move(scene), std::move(navmesh));
}

}  // namespace unscene
