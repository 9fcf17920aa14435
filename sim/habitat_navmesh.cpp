#include "sim/habitat_navmesh.h"

#include <cstdio>
#include <cstring>

#include "sim/error.h"
#include "sim/io.h"

namespace unscene {
namespace {

constexpr size_t kSettingsBytes = 56;  // 13 float32, 3 bools, one byte of padding

// Fixed-size little-endian fields, as the C structs habitat-sim writes lie on x86.
class Writer {
 public:
  template <class T>
  void put(T value) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    out_.append(bytes, sizeof(T));
  }
  void put_bytes(const std::vector<unsigned char>& bytes) {
    out_.append(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& source) : bytes_(bytes), source_(source) {}
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  std::vector<unsigned char> get_bytes(size_t n, const std::string& what) {
    need(n, what);
    std::vector<unsigned char> out(bytes_.begin() + at_, bytes_.begin() + at_ + n);
    at_ += n;
    return out;
  }
  size_t left() const { return bytes_.size() - at_; }

 private:
  void need(size_t n, const std::string& what) const {
    if (left() < n)
      throw Error(source_ + ": truncated navmesh: " + what + " needs " + std::to_string(n) +
                  " bytes, " + std::to_string(left()) + " left");
  }
  const std::string& bytes_;
  const std::string& source_;
  size_t at_ = 0;
};

static_assert(sizeof(float) == 4 && sizeof(int) == 4, "Habitat's layout has 32-bit fields");

}  // namespace

std::string habitat_navmesh_bytes(const DetourTiles& tiles, const NavMeshSettings& s) {
  Writer w;
  w.put<int32_t>(kHabitatNavMeshMagic);
  w.put<int32_t>(kHabitatNavMeshVersion);
  w.put<int32_t>(static_cast<int32_t>(tiles.tiles.size()));
  for (float v : tiles.origin) w.put<float>(v);
  w.put<float>(tiles.tile_width);
  w.put<float>(tiles.tile_height);
  w.put<int32_t>(tiles.max_tiles);
  w.put<int32_t>(tiles.max_polys);
  for (double v :
       {s.cell_size, s.cell_height, s.agent_height, s.agent_radius, s.agent_max_climb,
        s.agent_max_slope_deg, static_cast<double>(s.region_min_size),
        static_cast<double>(s.region_merge_size), s.edge_max_len, s.edge_max_error,
        static_cast<double>(s.verts_per_poly), s.detail_sample_dist, s.detail_sample_max_error})
    w.put<float>(static_cast<float>(v));
  w.put<uint8_t>(s.filter_low_hanging_obstacles);
  w.put<uint8_t>(s.filter_ledge_spans);
  w.put<uint8_t>(s.filter_walkable_low_height_spans);
  w.put<uint8_t>(0);
  for (const DetourTiles::Tile& tile : tiles.tiles) {
    w.put<uint32_t>(tile.ref);
    w.put<int32_t>(static_cast<int32_t>(tile.data.size()));
    w.put_bytes(tile.data);
  }
  return w.take();
}

DetourTiles parse_habitat_navmesh(const std::string& bytes, const std::string& source,
                                  std::optional<NavMeshSettings>* settings) {
  Reader r(bytes, source);
  const auto magic = r.get<int32_t>("the header");
  if (magic != kHabitatNavMeshMagic) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%08X", static_cast<unsigned>(magic));
    throw Error(source + ": not a Habitat navmesh (magic " + hex + ", expected 'MSET')");
  }
  const auto version = r.get<int32_t>("the header");
  if (version < 1 || version > kHabitatNavMeshVersion)
    throw Error(source + ": navmesh version " + std::to_string(version) + " (1 or 2 expected)");
  const auto count = r.get<int32_t>("the header");
  if (count < 0) throw Error(source + ": negative navmesh tile count " + std::to_string(count));
  DetourTiles out;
  for (float& v : out.origin) v = r.get<float>("the navmesh parameters");
  out.tile_width = r.get<float>("the navmesh parameters");
  out.tile_height = r.get<float>("the navmesh parameters");
  out.max_tiles = r.get<int32_t>("the navmesh parameters");
  out.max_polys = r.get<int32_t>("the navmesh parameters");
  if (settings) settings->reset();
  if (version >= 2) {
    NavMeshSettings s;
    float f[13];
    for (float& v : f) v = r.get<float>("the build settings");
    s.cell_size = f[0], s.cell_height = f[1], s.agent_height = f[2], s.agent_radius = f[3];
    s.agent_max_climb = f[4], s.agent_max_slope_deg = f[5];
    s.region_min_size = static_cast<int>(f[6]), s.region_merge_size = static_cast<int>(f[7]);
    s.edge_max_len = f[8], s.edge_max_error = f[9], s.verts_per_poly = static_cast<int>(f[10]);
    s.detail_sample_dist = f[11], s.detail_sample_max_error = f[12];
    s.filter_low_hanging_obstacles = r.get<uint8_t>("the build settings") != 0;
    s.filter_ledge_spans = r.get<uint8_t>("the build settings") != 0;
    s.filter_walkable_low_height_spans = r.get<uint8_t>("the build settings") != 0;
    r.get<uint8_t>("the build settings");
    static_assert(13 * 4 + 4 == kSettingsBytes);
    if (settings) *settings = s;
  }
  for (int i = 0; i < count; ++i) {
    const std::string what = "tile " + std::to_string(i);
    const auto ref = r.get<uint32_t>(what.c_str());
    const auto size = r.get<int32_t>(what.c_str());
    // habitat-sim stops at an empty record.
    if (ref == 0 || size == 0) break;
    if (size < 0) throw Error(source + ": " + what + " has negative size " + std::to_string(size));
    out.tiles.push_back({ref, r.get_bytes(static_cast<size_t>(size), what)});
  }
  return out;
}

void save_habitat_navmesh(const NavMesh& navmesh, const NavMeshSettings& settings,
                          const std::filesystem::path& path) {
  write_file_atomic(path, habitat_navmesh_bytes(navmesh.detour_tiles(), settings));
}

NavMesh load_habitat_navmesh(const std::filesystem::path& path,
                             std::optional<NavMeshSettings>* settings) {
  const std::string source = path.string();
  return NavMesh::from_detour_tiles(parse_habitat_navmesh(read_file(path), source, settings),
                                    source);
}

}  // namespace unscene
