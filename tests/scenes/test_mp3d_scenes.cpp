// Habitat / Matterport3D scene folders: our procedural houses exported in MP3D's layout and
// loaded back must give the same rooms, navmesh, maps, episodes and metrics as the native
// build; the .house and .navmesh readers refuse malformed files with one line naming them.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <tuple>

#include "sim/env.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/habitat_navmesh.h"
#include "sim/house_generator.h"
#include "sim/io.h"
#include "sim/mp3d_house.h"
#include "sim/mp3d_scene.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

// The message of the Error that `f` throws, or "" when it throws none.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Four val houses (two L-shaped, two U-shaped), as plans (native) and exported as MP3D
// scene folders.
class Mp3dExport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::vector<HousePlan> plans;
    for (int i = 0; i < 4; ++i) plans.push_back(generate_house(Split::val, 7, i));
    native_dir_ = new std::string(testing::write_plans("mp3d-native", plans));
    scenes_dir_ = new std::string(testing::scratch_dir("mp3d-scenes"));
    native_ = new HouseSet(*native_dir_);
    for (const std::string& id : native_->ids()) export_mp3d_scene(native_->get(id), *scenes_dir_);
    loaded_ = new HouseSet(*scenes_dir_);
  }
  static void TearDownTestSuite() {
    delete loaded_;
    delete native_;
    delete scenes_dir_;
    delete native_dir_;
  }
  static fs::path scene_file(const std::string& id, const std::string& ext) {
    return fs::path(*scenes_dir_) / id / (id + ext);
  }

  static std::string* native_dir_;
  static std::string* scenes_dir_;
  static HouseSet* native_;
  static HouseSet* loaded_;
};
std::string* Mp3dExport::native_dir_ = nullptr;
std::string* Mp3dExport::scenes_dir_ = nullptr;
HouseSet* Mp3dExport::native_ = nullptr;
HouseSet* Mp3dExport::loaded_ = nullptr;

TEST_F(Mp3dExport, WritesHabitatSceneFoldersThatListAsScenes) {
  ASSERT_EQ(loaded_->ids(), native_->ids());
  for (const std::string& id : native_->ids()) {
    EXPECT_TRUE(loaded_->is_habitat_scene(id));
    for (const char* ext : {".glb", ".house", ".navmesh"})
      EXPECT_TRUE(fs::is_regular_file(scene_file(id, ext))) << id << ext;
    // The H line's counts match the sections: the parser reads by them and checks the end.
    const Mp3dHouse h = load_mp3d_house(scene_file(id, ".house"));
    const HousePlan& plan = native_->get(id).plan();
    EXPECT_EQ(h.name, id);
    EXPECT_EQ(h.levels.size(), 1u);
    EXPECT_EQ(h.regions.size(), plan.rooms.size());
    EXPECT_EQ(h.surfaces.size(), plan.rooms.size());
    EXPECT_EQ(h.panoramas.size(), plan.rooms.size());
    EXPECT_GE(h.portals.size(), plan.doors.size());
    EXPECT_GT(h.vertices.size(), 3 * plan.rooms.size());
    // The first line and the H line open the file; every portal line precedes every
    // panorama line.
    const std::string text = read_file(scene_file(id, ".house"));
    EXPECT_EQ(text.rfind("ASCII 1.1\nH  " + id + " val ", 0), 0u);
    EXPECT_LT(text.rfind("\nP  " + std::to_string(h.portals.size() - 1) + " "),
              text.find("\nS  0 "));
    EXPECT_GT(text.find("\nP  " + h.panoramas.front().name), text.rfind("\nV  "));
  }
}

TEST_F(Mp3dExport, GlbIsZUp) {
  const std::string id = native_->ids().front();
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string error, warning;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &error, &warning, scene_file(id, ".glb").string()))
      << error;
  const tinygltf::Accessor& positions =
      model.accessors[model.meshes[0].primitives[0].attributes.at("POSITION")];
  const Rect site = bounding_rect(native_->get(id).plan().footprint);
  // Up is +Z: heights from the lawn (2 cm below the floor) to the top of the walls; the
  // plan's z runs along -y.
  EXPECT_NEAR(positions.minValues[2], -0.02, 1e-4);
  EXPECT_NEAR(positions.maxValues[2], native_->get(id).plan().wall_height, 1e-4);
  EXPECT_LE(positions.minValues[1], -site.max.y());
  EXPECT_GE(positions.maxValues[1], -site.min.y());
}

TEST_F(Mp3dExport, RoomsMatchTheNativeLoad) {
  for (const std::string& id : native_->ids()) {
    const HousePlan& a = native_->get(id).plan();
    const HousePlan& b = loaded_->get(id).plan();
    ASSERT_EQ(a.rooms.size(), b.rooms.size()) << id;
    EXPECT_EQ(b.split, Split::val);
    for (size_t r = 0; r < a.rooms.size(); ++r) {
      EXPECT_EQ(a.rooms[r].type, b.rooms[r].type) << id << " room " << r;
      EXPECT_NEAR(signed_area(a.rooms[r].polygon), signed_area(b.rooms[r].polygon), 2e-3)
          << id << " room " << r;
      const Rect ra = bounding_rect(a.rooms[r].polygon), rb = bounding_rect(b.rooms[r].polygon);
      EXPECT_LT((ra.min - rb.min).norm() + (ra.max - rb.max).norm(), 2e-4);
    }
    EXPECT_NEAR(a.wall_height, b.wall_height, 1e-4);
  }
}

// A triangle's place, to pair triangles across the glb (which groups them by material).
std::tuple<long, long, long, long, long, long> triangle_key(const Mesh& mesh, size_t t) {
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (int k = 0; k < 3; ++k) c += mesh.positions[mesh.indices[3 * t + k]] / 3;
  const Eigen::Vector3f& n = mesh.normals[mesh.indices[3 * t]];
  auto mm = [](float v) { return std::lround(v * 1000); };
  return {mm(c.x()), mm(c.y()), mm(c.z()), mm(n.x()), mm(n.y()), mm(n.z())};
}

TEST_F(Mp3dExport, MeshSurfacesAndRoomIdsMatch) {
  for (const std::string& id : native_->ids()) {
    const Scene& a = native_->get(id).scene;
    const Scene& b = loaded_->get(id).scene;
    ASSERT_EQ(a.mesh.triangle_count(), b.mesh.triangle_count()) << id;
    std::multimap<std::tuple<long, long, long, long, long, long>, size_t> native_at;
    for (size_t t = 0; t < a.mesh.triangle_count(); ++t)
      native_at.emplace(triangle_key(a.mesh, t), t);
    size_t paired = 0, surface_same = 0, room_same = 0, floors = 0, floors_same = 0;
    size_t facing = 0, facing_same = 0;
    // Walls and furniture are both obstacles; only what the navmesh and maps read counts.
    auto walkable_class = [](Surface s) {
      return s == Surface::floor ? 0 : s == Surface::ceiling ? 1 : s == Surface::ground ? 2 : 3;
    };
    for (size_t t = 0; t < b.mesh.triangle_count(); ++t) {
      const auto it = native_at.find(triangle_key(b.mesh, t));
      if (it == native_at.end()) continue;
      const size_t u = it->second;
      native_at.erase(it);
      ++paired;
      const Surface sa = a.surface_of_triangle(u), sb = b.surface_of_triangle(t);
      surface_same += walkable_class(sa) == walkable_class(sb);
      room_same += a.mesh.triangle_room[u] == b.mesh.triangle_room[t];
      Vec3 centre = Vec3::Zero();
      for (int k = 0; k < 3; ++k)
        centre += a.mesh.positions[a.mesh.indices[3 * u + k]].cast<double>() / 3;
      // Faces that look into their native room (a probe 5 cm along the normal lies in it)
      // must get it; the native build gives wall tops and ends the room of one side.
      const Eigen::Vector3f& nf = a.mesh.normals[a.mesh.indices[3 * u]];
      const auto looked_into = a.room_at(Vec3(centre + 0.05 * nf.cast<double>()));
      if (std::abs(nf.y()) < 0.1 && looked_into && *looked_into == a.mesh.triangle_room[u]) {
        ++facing;
        facing_same += b.mesh.triangle_room[t] == a.mesh.triangle_room[u];
      }
      // Floors lying in their native room keep it. (The native ear clipping of one L-shaped
      // room in val-7-0003 puts two of its floor triangles inside the next room, where the
      // loader, going by position, files them.)
      if (sa == Surface::floor && a.room_at(centre) == a.mesh.triangle_room[u]) {
        ++floors;
        floors_same += sb == Surface::floor && a.mesh.triangle_room[u] == b.mesh.triangle_room[t];
      }
    }
    const double n = static_cast<double>(a.mesh.triangle_count());
    EXPECT_EQ(paired, a.mesh.triangle_count()) << id;
    EXPECT_GT(floors, 0u);
    EXPECT_EQ(floors, floors_same) << id;
    EXPECT_GE(surface_same / n, 0.995) << id;
    EXPECT_GT(facing, a.mesh.triangle_count() / 4);
    EXPECT_GE(facing_same, facing - facing / 200) << id;
    // Texture kinds survive the glb.
    std::set<std::string> kinds_a, kinds_b;
    for (const auto& m : a.materials) kinds_a.insert(m.material.kind);
    for (const auto& m : b.materials) kinds_b.insert(m.material.kind);
    EXPECT_EQ(kinds_a, kinds_b);
    std::cout << id << ": " << paired << " triangles paired, surfaces " << surface_same / n
              << ", room ids " << room_same / n << " (" << facing_same << " of " << facing
              << " faces that look into a room)\n";
  }
}

// Geodesic distances between seeded random navigable points, native and loaded.
void expect_same_geodesics(const House& a, const House& b, double tolerance, double share,
                           const std::string& what) {
  Rng rng(17);
  int close = 0, pairs = 0;
  for (int i = 0; i < 150; ++i) {
    const Vec3 p = a.navmesh.random_point(rng), q = a.navmesh.random_point(rng);
    const double da = a.navmesh.geodesic_distance(p, q), db = b.navmesh.geodesic_distance(p, q);
    if (da == kUnreachable) continue;
    ++pairs;
    close += std::abs(da - db) <= tolerance * std::max(1.0, da);
  }
  ASSERT_GT(pairs, 100) << what;
  EXPECT_GE(close, share * pairs) << what << ": " << close << " of " << pairs;
}

TEST_F(Mp3dExport, NavmeshFileGivesTheNativeNavmesh) {
  for (const std::string& id : native_->ids()) {
    const House& a = native_->get(id);
    const House& b = loaded_->get(id);
    EXPECT_EQ(a.navmesh.polygon_count(), b.navmesh.polygon_count());
    EXPECT_EQ(a.navmesh.island_count(), b.navmesh.island_count());
    expect_same_geodesics(a, b, 1e-6, 1.0, id + " (.navmesh)");
  }
}

TEST_F(Mp3dExport, RecastOnTheGlbGivesNearlyTheNativeNavmesh) {
  auto area = [](const NavMesh& m) {
    double sum = 0;
    for (int i = 0; i < m.island_count(); ++i) sum += m.island_area(i);
    return sum;
  };
  for (const std::string& id : native_->ids()) {
    // The same scene folder without its .navmesh: built with Recast from the loaded glb.
    const fs::path dir = fs::path(testing::scratch_dir("mp3d-no-navmesh-" + id)) / id;
    make_directories(dir);
    for (const char* ext : {".glb", ".house"}) fs::copy_file(scene_file(id, ext), dir / (id + ext));
    const HouseSet set(dir);
    ASSERT_EQ(set.ids(), std::vector<std::string>{id});
    const House& a = native_->get(id);
    const House& b = set.get(id);
    EXPECT_NEAR(area(b.navmesh), area(a.navmesh), 0.02 * area(a.navmesh)) << id;
    // Same geometry and walkable marks: within 1% (or 1 cm) for 97% of the pairs.
    expect_same_geodesics(a, b, 0.01, 0.97, id + " (Recast)");
  }
}

TEST_F(Mp3dExport, TopDownMapsAndEgoCropsMatch) {
  for (const std::string& id : native_->ids()) {
    const TopDownMaps& a = native_->get(id).topdown;
    const TopDownMaps& b = loaded_->get(id).topdown;
    ASSERT_EQ(a.grid.rows, b.grid.rows);
    ASSERT_EQ(a.grid.cols, b.grid.cols);
    EXPECT_EQ(a.room_types, b.room_types);
    size_t room_same = 0, nav_same = 0;
    for (size_t i = 0; i < a.room.size(); ++i)
      room_same += a.room[i] == b.room[i], nav_same += a.navigable[i] == b.navigable[i];
    EXPECT_GE(room_same, a.room.size() - a.room.size() / 1000) << id;
    EXPECT_EQ(nav_same, a.navigable.size()) << id;
    Rng rng(5);
    size_t cells = 0, same = 0;
    for (int i = 0; i < 20; ++i) {
      const Pose pose{native_->get(id).navmesh.random_point(rng), rng.uniform(-M_PI, M_PI)};
      const auto ca = ego_crops(a, pose), cb = ego_crops(b, pose);
      for (int t = 0; t < kNumTargetTypes; ++t)
        for (size_t k = 0; k < ca[t].size(); ++k) ++cells, same += ca[t][k] == cb[t][k];
    }
    EXPECT_GE(same, cells - cells / 1000) << id;
  }
}

// A scripted agent that needs no renderer: turn towards the next corner of the shortest
// path to the aim point, step forward, stop within 0.3 m.
EpisodeMetrics follow(const House& house, const Episode& episode) {
  Env env(house);
  env.reset(episode);
  while (!env.done()) {
    const Pose& pose = env.pose();
    const ShortestPath path = house.navmesh.shortest_path(pose.position, episode.aim_position);
    if (path.points.size() < 2 || (path.points.back() - pose.position).norm() < 0.3) {
      env.step(Action::stop);
      continue;
    }
    Vec3 to = path.points[1] - pose.position;
    to.y() = 0;
    const double want = std::atan2(-to.x(), -to.z());
    const double turn = wrap_angle(want - pose.yaw);
    env.step(std::abs(turn) < 0.1 ? Action::move_forward
             : turn > 0           ? Action::turn_left
                                  : Action::turn_right);
  }
  return env.metrics();
}

TEST_F(Mp3dExport, EpisodesAndMetricsMatch) {
  const auto a = generate_episodes(*native_, native_->ids(), 12, 9);
  const auto b = generate_episodes(*loaded_, loaded_->ids(), 12, 9);
  ASSERT_EQ(a.size(), b.size());
  double spl_a = 0, spl_b = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].scene_id, b[i].scene_id);
    EXPECT_EQ(a[i].target, b[i].target);
    EXPECT_LT((a[i].start_position - b[i].start_position).norm(), 1e-6);
    EXPECT_NEAR(a[i].geodesic_distance, b[i].geodesic_distance, 1e-6);
    ASSERT_EQ(a[i].goals.size(), b[i].goals.size());
    EXPECT_LT((a[i].goal_position() - b[i].goal_position()).norm(), 1e-6);
    const EpisodeMetrics ma = follow(native_->get(a[i].scene_id), a[i]);
    const EpisodeMetrics mb = follow(loaded_->get(b[i].scene_id), b[i]);
    EXPECT_EQ(ma.success, mb.success);
    EXPECT_EQ(ma.steps, mb.steps);
    EXPECT_NEAR(ma.spl, mb.spl, 1e-6);
    spl_a += ma.spl, spl_b += mb.spl;
  }
  EXPECT_GT(spl_a, 0.5 * a.size());  // the scripted agent mostly succeeds
  EXPECT_NEAR(spl_a, spl_b, 1e-6);
}

TEST_F(Mp3dExport, SceneDatasetFileListsScenes) {
  const fs::path file = fs::path(testing::scratch_dir("mp3d-dataset")) / "scenes.txt";
  const std::vector<std::string> ids = {native_->ids()[0], native_->ids()[1]};
  write_file_atomic(file, "# two scenes\n" + (fs::path(*scenes_dir_) / ids[0]).string() + "\n" +
                              scene_file(ids[1], ".glb").string() + "   # by its glb\n\n");
  const HouseSet set(file);
  EXPECT_EQ(set.ids(), ids);
  EXPECT_EQ(set.get(ids[1]).plan().rooms.size(), native_->get(ids[1]).plan().rooms.size());
  write_file_atomic(file, "no/such/scene\n");
  EXPECT_EQ(error_of([&] { HouseSet{file}; }),
            file.string() + ":1: 'no/such/scene' is not a Habitat scene folder or glb");
}

TEST_F(Mp3dExport, MissingGlbIsNamed) {
  const std::string id = native_->ids().front();
  const fs::path dir = fs::path(testing::scratch_dir("mp3d-no-glb")) / id;
  make_directories(dir);
  fs::copy_file(scene_file(id, ".house"), dir / (id + ".house"));
  const HouseSet set(dir);
  EXPECT_EQ(error_of([&] { set.get(id); }),
            (dir / (id + ".glb")).string() + ": missing (the scene's mesh)");
}

TEST_F(Mp3dExport, NavmeshRoundTripsByteForByte) {
  const std::string id = native_->ids().front();
  const std::string bytes = read_file(scene_file(id, ".navmesh"));
  std::optional<NavMeshSettings> settings;
  const DetourTiles tiles = parse_habitat_navmesh(bytes, "x.navmesh", &settings);
  ASSERT_TRUE(settings.has_value());
  EXPECT_FLOAT_EQ(settings->cell_size, 0.05f);
  EXPECT_FLOAT_EQ(settings->agent_radius, 0.1f);
  EXPECT_EQ(settings->verts_per_poly, 6);
  EXPECT_TRUE(settings->filter_ledge_spans);
  ASSERT_EQ(tiles.tiles.size(), 1u);
  EXPECT_EQ(habitat_navmesh_bytes(tiles, *settings), bytes);
  // Header: magic 'MSET', version 2, one tile; 12 + 28 + 56 bytes before the first tile.
  EXPECT_EQ(bytes.substr(0, 4), std::string("TESM"));
  EXPECT_EQ(bytes.size(), 12 + 28 + 56 + 8 + tiles.tiles[0].data.size());
  // The tile is standard Detour data ('DNAV' magic, version 7).
  EXPECT_EQ(std::string(tiles.tiles[0].data.begin(), tiles.tiles[0].data.begin() + 4), "VAND");
  // Version 1 has no settings block.
  std::string v1 = bytes.substr(0, 40) + bytes.substr(96);
  v1[4] = 1;
  const DetourTiles tiles1 = parse_habitat_navmesh(v1, "v1.navmesh", &settings);
  EXPECT_FALSE(settings.has_value());
  EXPECT_EQ(tiles1.tiles[0].data, tiles.tiles[0].data);
  const NavMesh loaded = NavMesh::from_detour_tiles(tiles1, "v1.navmesh");
  EXPECT_EQ(loaded.polygon_count(), native_->get(id).navmesh.polygon_count());
}

TEST(HabitatNavmesh, MalformedFilesAreRefusedNamingTheFile) {
  const fs::path dir = testing::scratch_dir("bad-navmesh");
  const fs::path bad = dir / "bad.navmesh";
  write_file_atomic(bad, std::string("NOPE") + std::string(100, '\0'));
  EXPECT_EQ(error_of([&] { load_habitat_navmesh(bad); }),
            bad.string() + ": not a Habitat navmesh (magic 0x45504F4E, expected 'MSET')");
  const auto house = House::build(testing::two_room_plan());
  const std::string good = habitat_navmesh_bytes(house->navmesh.detour_tiles(), NavMeshSettings{});
  write_file_atomic(bad, good.substr(0, good.size() - 10));
  EXPECT_EQ(error_of([&] {
              load_habitat_navmesh(bad);
            }).rfind(bad.string() + ": truncated navmesh: tile 0 needs ", 0),
            0u);
  std::string version = good;
  version[4] = 9;
  write_file_atomic(bad, version);
  EXPECT_EQ(error_of([&] { load_habitat_navmesh(bad); }),
            bad.string() + ": navmesh version 9 (1 or 2 expected)");
  std::string not_detour = good;
  not_detour[12 + 28 + 56 + 8] = 'X';
  write_file_atomic(bad, not_detour);
  EXPECT_EQ(error_of([&] { load_habitat_navmesh(bad); }),
            bad.string() + ": navmesh tile is not Detour data");
}

// A small .house in MP3D's real order: one level, two regions, one portal, two floor
// surfaces with their vertices, two panoramas (P lines again), an image, a category, an
// object and a segment.
const char* kHouse = R"(ASCII 1.1
H  demo_house -  1 2 8 2 1 1 1 2 1 1  0 0 0 0 0  0 -4 0  8 0 2.5  0 0 0 0 0
L  0 2 -  4 -2 1.2  0 -4 0  8 0 2.5  0 0 0 0 0
R  0 0 0 0 k  2 -2 0.1  0 -4 0  4 0 2.5  2.5  0 0 0 0
R  1 0 0 0 b  6 -2 0.1  4 -4 0  8 0 2.5  2.5  0 0 0 0
P  0 0 1 door  3.9 -2.5 0  4.1 -1.5 2.1  0 0 0 0
S  0 0 0 floor  2 -2 0  0 0 1  0 -4 0  4 0 0  0 0 0 0 0
S  1 1 0 floor  6 -2 0  0 0 1  4 -4 0  8 0 0  0 0 0 0 0
V  0 0 -  0 -4 0  0 0 1  0 0 0
V  1 0 -  4 -4 0  0 0 1  0 0 0
V  2 0 -  4 0 0  0 0 1  0 0 0
V  3 0 -  0 0 0  0 0 1  0 0 0
V  4 1 -  4 -4 0  0 0 1  0 0 0
V  5 1 -  8 -4 0  0 0 1  0 0 0
V  6 1 -  8 0 0  0 0 1  0 0 0
V  7 1 -  4 0 0  0 0 1  0 0 0
P  f4d03f729dfc49068db327584455e975  0 0 0  2 -2 1.5  0 0 0 0 0
P  0a1b2c3d4e5f60718293a4b5c6d7e8f9  1 1 0  6 -2 1.5  0 0 0 0 0
I  0 0 img_0 0 0  1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1  1 0 0 0 1 0 0 0 1  1280 1024  2 -2 1.5  0 0 0 0 0
C  0 1 wall 1 wall 0 0 0 0 0
O  0 0 0  2 -2 1  1 0 0  0 1 0  0.5 0.5 0.5 0 0 0 0 0 0 0 0
E  0 0 1 0.5  2 -2 1  1.5 -2.5 0.5  2.5 -1.5 1.5  0 0 0 0 0
)";

TEST(Mp3dHouseFile, ParsesTheRealOrderByTheCounts) {
  const Mp3dHouse h = parse_mp3d_house(kHouse, "demo.house");
  EXPECT_EQ(h.name, "demo_house");
  ASSERT_EQ(h.regions.size(), 2u);
  EXPECT_EQ(h.regions[0].label, 'k');
  EXPECT_EQ(h.regions[1].label, 'b');
  EXPECT_DOUBLE_EQ(h.regions[1].height, 2.5);
  ASSERT_EQ(h.portals.size(), 1u);
  EXPECT_EQ(h.portals[0].region0, 0);
  EXPECT_EQ(h.portals[0].region1, 1);
  EXPECT_EQ(h.portals[0].label, "door");
  ASSERT_EQ(h.panoramas.size(), 2u);
  EXPECT_EQ(h.panoramas[0].name, "f4d03f729dfc49068db327584455e975");
  EXPECT_EQ(h.panoramas[1].region, 1);
  EXPECT_DOUBLE_EQ(h.panoramas[1].position.z(), 1.5);
  EXPECT_EQ(h.image_count, 1);
  EXPECT_EQ(h.object_count, 1);
  const auto polygon = h.region_polygon(1);
  ASSERT_EQ(polygon.size(), 4u);
  EXPECT_EQ(polygon[1], Vec2(8, -4));
  EXPECT_EQ(*room_type_of_mp3d_label('k'), RoomType::kitchen);
  EXPECT_EQ(*room_type_of_mp3d_label('l'), RoomType::living_room);
  EXPECT_FALSE(room_type_of_mp3d_label('x').has_value());
  // Written back with the same counts, and parsed again alike.
  Mp3dHouse written = h;
  written.image_count = written.category_count = written.object_count = written.segment_count = 0;
  const Mp3dHouse again = parse_mp3d_house(mp3d_house_text(written), "again.house");
  EXPECT_EQ(again.portals.size(), 1u);
  EXPECT_EQ(again.panoramas[0].name, h.panoramas[0].name);
  EXPECT_EQ(again.region_polygon(0), h.region_polygon(0));
}

TEST(Mp3dHouseFile, MalformedFilesGiveOneLineNamingTheFile) {
  const std::string text = kHouse;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  auto error = [](const std::string& t) {
    const std::string e = error_of([&] { parse_mp3d_house(t, "bad.house"); });
    EXPECT_EQ(e.find('\n'), std::string::npos);
    return e;
  };
  // Truncated after the vertices.
  EXPECT_EQ(error(text.substr(0, text.find("P  f4d0"))),
            "bad.house: ends before panorama 0 of 2 that the H line counts (P line)");
  // Two portals counted, one present: the next line is a surface.
  EXPECT_EQ(error(with("2 1 1  0 0 0 0 0", "2 2 1  0 0 0 0 0")),
            "bad.house:7: expected portal 1 of 2 (a P line), found a S line: the counts on the H "
            "line do not match the file");
  // No portal counted: the portal line is read as the first surface.
  EXPECT_EQ(error(with("2 1 1  0 0 0 0 0", "2 0 1  0 0 0 0 0")),
            "bad.house:6: expected surface 0 of 2 (a S line), found a P line: the counts on the H "
            "line do not match the file");
  // One panorama fewer counted: a P line is left over where the images begin.
  EXPECT_EQ(error(with("H  demo_house -  1 2 8", "H  demo_house -  1 1 8")),
            "bad.house:18: expected image 0 of 1 (a I line), found a P line: the counts on the H "
            "line do not match the file");
  EXPECT_EQ(error(with("R  1 0 0 0 b  6", "R  1 0 0 0 b  six")),
            "bad.house:5: field 7 of the R line is not a number: 'six'");
  EXPECT_EQ(error(with("V  5 1 -", "V  5 7 -")), "bad.house:14: the V line names surface 7 of 2");
  EXPECT_EQ(error("PLY\n"),
            "bad.house:1: not an MP3D .house file (it must begin with 'ASCII 1.1')");
  EXPECT_EQ(error(text + "E  1 0 1 0.5\n"),
            "bad.house:23: a E line after every line that the H line counts: the counts do not "
            "match the file");
}

// What real MP3D glbs have and ours do not: node transforms, 16-bit indices, no normals, a
// base-colour texture. A 4 m x 4 m floor quad under a translated node, its texture red on
// the left and green on the right, in a one-region scene folder.
TEST(HabitatScene, LoadsATexturedTransformedGlb) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  const float positions[] = {0, 0, 0, 4, 0, 0, 4, 4, 0, 0, 4, 0};  // MP3D frame, z up
  const float uvs[] = {0.1f, 0.5f, 0.9f, 0.5f, 0.9f, 0.5f, 0.1f, 0.5f};
  const uint16_t indices[] = {0, 1, 2, 0, 2, 3};
  tinygltf::Buffer buffer;
  auto append = [&](const void* data, size_t bytes) {
    const size_t at = buffer.data.size();
    buffer.data.resize(at + bytes);
    std::memcpy(buffer.data.data() + at, data, bytes);
    return at;
  };
  const size_t p_at = append(positions, sizeof positions), uv_at = append(uvs, sizeof uvs),
               i_at = append(indices, sizeof indices);
  model.buffers.push_back(buffer);
  auto view = [&](size_t at, size_t bytes) {
    tinygltf::BufferView v;
    v.buffer = 0, v.byteOffset = at, v.byteLength = bytes;
    model.bufferViews.push_back(v);
    return static_cast<int>(model.bufferViews.size() - 1);
  };
  auto accessor = [&](int v, int component, int type, size_t count) {
    tinygltf::Accessor a;
    a.bufferView = v, a.componentType = component, a.type = type, a.count = count;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  };
  tinygltf::Primitive prim;
  prim.attributes["POSITION"] =
      accessor(view(p_at, sizeof positions), TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 4);
  model.accessors.back().minValues = {0, 0, 0};
  model.accessors.back().maxValues = {4, 4, 0};
  prim.attributes["TEXCOORD_0"] =
      accessor(view(uv_at, sizeof uvs), TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, 4);
  prim.indices = accessor(view(i_at, sizeof indices), TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                          TINYGLTF_TYPE_SCALAR, 6);
  prim.material = 0;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.primitives.push_back(prim);
  model.meshes.push_back(mesh);
  tinygltf::Image image;
  image.width = 2, image.height = 1, image.component = 4, image.bits = 8;
  image.pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image.mimeType = "image/png";
  image.image = {255, 0, 0, 255, 0, 255, 0, 255};
  model.images.push_back(image);
  tinygltf::Texture texture;
  texture.source = 0;
  model.textures.push_back(texture);
  tinygltf::Material material;
  material.name = "scan_texture";
  material.pbrMetallicRoughness.baseColorTexture.index = 0;
  model.materials.push_back(material);
  tinygltf::Node child, parent;
  child.mesh = 0;
  parent.translation = {10, 20, 0};
  parent.children = {1};
  model.nodes = {parent, child};
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  const fs::path dir = fs::path(testing::scratch_dir("textured-scene")) / "scan";
  make_directories(dir);
  tinygltf::TinyGLTF writer;
  ASSERT_TRUE(
      writer.WriteGltfSceneToFile(&model, (dir / "scan.glb").string(), true, true, false, true));
  write_file_atomic(dir / "scan.house",
                    "ASCII 1.1\n"
                    "H  scan -  0 0 4 1 0 0 0 1 0 1  0 0 0 0 0  10 20 0  14 24 2.5  0 0 0 0 0\n"
                    "L  0 1 -  12 22 0  10 20 0  14 24 2.5  0 0 0 0 0\n"
                    "R  0 0 0 0 k  12 22 0  10 20 0  14 24 2.5  2.5  0 0 0 0\n"
                    "S  0 0 0 floor  12 22 0  0 0 1  10 20 0  14 24 0  0 0 0 0 0\n"
                    "V  0 0 -  10 20 0  0 0 1  0 0 0\n"
                    "V  1 0 -  14 20 0  0 0 1  0 0 0\n"
                    "V  2 0 -  14 24 0  0 0 1  0 0 0\n"
                    "V  3 0 -  10 24 0  0 0 1  0 0 0\n");
  const auto paths = find_habitat_scene(dir);
  ASSERT_TRUE(paths.has_value());
  EXPECT_EQ(paths->name, "scan");
  EXPECT_TRUE(paths->navmesh.empty());
  const Scene loaded = load_habitat_scene(*paths);
  ASSERT_EQ(loaded.mesh.triangle_count(), 2u);
  ASSERT_EQ(loaded.plan.rooms.size(), 1u);
  EXPECT_EQ(loaded.plan.rooms[0].type, RoomType::kitchen);
  // Habitat (x, z, -y) of MP3D: the quad spans x 10..14, z -24..-20, at y 0.
  EXPECT_NEAR(signed_area(loaded.plan.rooms[0].polygon), 16, 1e-9);
  const Rect room = bounding_rect(loaded.plan.rooms[0].polygon);
  EXPECT_EQ(room.min, Vec2(10, -24));
  EXPECT_EQ(room.max, Vec2(14, -20));
  std::vector<Vec3> colors;
  for (size_t t = 0; t < 2; ++t) {
    EXPECT_EQ(loaded.surface_of_triangle(t), Surface::floor);
    EXPECT_EQ(loaded.mesh.triangle_room[t], 0);
    EXPECT_GT(loaded.mesh.normals[loaded.mesh.indices[3 * t]].y(), 0.99f);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& p = loaded.mesh.positions[loaded.mesh.indices[3 * t + k]];
      EXPECT_NEAR(p.y(), 0, 1e-6);
      EXPECT_GE(p.x(), 10 - 1e-5);
      EXPECT_LE(p.z(), -20 + 1e-5);
    }
    colors.push_back(loaded.materials[loaded.mesh.triangle_material[t]].material.color);
    EXPECT_EQ(loaded.materials[loaded.mesh.triangle_material[t]].material.kind, "paint");
  }
  // Triangle 0's corners have u 0.1, 0.9, 0.9: its centre samples the green texel; triangle
  // 1's (0.1, 0.9, 0.1) the red one.
  EXPECT_EQ(colors[0], Vec3(0, 1, 0));
  EXPECT_EQ(colors[1], Vec3(1, 0, 0));
  // Without a navmesh file the House gets one from Recast: the quad, eroded by the radius.
  const auto house = House::from_scene(load_habitat_scene(*paths));
  EXPECT_TRUE(house->navmesh.is_navigable(Vec3(12, 0, -22)));
  EXPECT_FALSE(house->navmesh.is_navigable(Vec3(12, 0, -19)));
}

TEST_F(Mp3dExport, OtherLevelsBoundLevelZerosNavmesh) {
  const std::string id = native_->ids().front();
  Mp3dHouse h = load_mp3d_house(scene_file(id, ".house"));
  EXPECT_FALSE(level0_heights(h).has_value());  // one level: nothing to cut
  // A second storey 3 m up: level 0's band ends 0.5 m under it, and the navmesh (all on
  // the ground floor) keeps every polygon.
  Mp3dLevel upstairs = h.levels.front();
  upstairs.box.lo.z() += 3, upstairs.box.hi.z() += 3;
  h.levels.push_back(upstairs);
  Mp3dRegion bedroom = h.regions.front();
  bedroom.level = 1, bedroom.label = 'b';
  bedroom.box.lo.z() += 3, bedroom.box.hi.z() += 3;
  h.regions.push_back(bedroom);
  const auto band = level0_heights(h);
  ASSERT_TRUE(band.has_value());
  EXPECT_DOUBLE_EQ(band->first, -0.5);
  EXPECT_DOUBLE_EQ(band->second, 2.5);
  const fs::path dir = fs::path(testing::scratch_dir("mp3d-two-levels")) / id;
  make_directories(dir);
  for (const char* ext : {".glb", ".navmesh"}) fs::copy_file(scene_file(id, ext), dir / (id + ext));
  save_mp3d_house(h, dir / (id + ".house"));
  const HouseSet set(dir);
  const House& a = native_->get(id);
  const House& b = set.get(id);
  EXPECT_EQ(b.plan().rooms.size(), a.plan().rooms.size());  // level 0's rooms only
  EXPECT_EQ(b.navmesh.island_count(), a.navmesh.island_count());
  expect_same_geodesics(a, b, 1e-6, 1.0, id + " (two levels)");
}

TEST(NavMeshHeights, PolygonsOutsideTheBandLeaveEveryQuery) {
  const auto house = House::build(testing::two_room_plan());
  NavMesh kept = NavMesh::build(house->scene);
  kept.keep_heights(-1, 1);
  EXPECT_EQ(kept.island_count(), house->navmesh.island_count());
  EXPECT_NEAR(kept.island_area(0), house->navmesh.island_area(0), 1e-9);
  EXPECT_EQ(kept.triangles().size(), house->navmesh.triangles().size());
  NavMesh cut = NavMesh::build(house->scene);
  cut.keep_heights(0.5, 3);
  EXPECT_EQ(cut.island_count(), 0);
  EXPECT_TRUE(cut.triangles().empty());
  EXPECT_FALSE(cut.is_navigable(Vec3(2, 0, 2)));
  EXPECT_TRUE(house->navmesh.is_navigable(Vec3(2, 0, 2)));
}

}  // namespace
}  // namespace unscene
