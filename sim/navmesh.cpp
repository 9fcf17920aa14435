#include "sim/navmesh.h"

#include <DetourCommon.h>
#include <DetourNavMesh.h>
#include <DetourNavMeshBuilder.h>
#include <DetourNavMeshQuery.h>
#include <Recast.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>

#include "sim/error.h"
#include "sim/log.h"

namespace unscene {
namespace {

constexpr unsigned short kWalkableFlag = 1;
constexpr int kMaxPathPolys = 4096;
constexpr int kMaxQueryNodes = 8192;
const float kSearchExtents[3] = {2.0f, 4.0f, 2.0f};

template <auto Free>
struct Deleter {
  template <class T>
  void operator()(T* p) const {
    Free(p);
  }
};
using HeightfieldPtr = std::unique_ptr<rcHeightfield, Deleter<rcFreeHeightField>>;
using CompactPtr = std::unique_ptr<rcCompactHeightfield, Deleter<rcFreeCompactHeightfield>>;
using ContoursPtr = std::unique_ptr<rcContourSet, Deleter<rcFreeContourSet>>;
using PolyMeshPtr = std::unique_ptr<rcPolyMesh, Deleter<rcFreePolyMesh>>;
using DetailPtr = std::unique_ptr<rcPolyMeshDetail, Deleter<rcFreePolyMeshDetail>>;
using NavMeshPtr = std::unique_ptr<dtNavMesh, Deleter<dtFreeNavMesh>>;
using QueryPtr = std::unique_ptr<dtNavMeshQuery, Deleter<dtFreeNavMeshQuery>>;

// Recast logs through a context object; ours forwards errors to the sim logger.
class RecastLog : public rcContext {
 public:
  RecastLog() : rcContext(true) {}

 protected:
  void doLog(const rcLogCategory category, const char* message, const int) override {
    if (category == RC_LOG_ERROR) unscene::log(Module::sim).error("recast: {}", message);
  }
};

Vec3 to_vec(const float* p) { return {p[0], p[1], p[2]}; }
std::array<float, 3> to_float(const Vec3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

}  // namespace

struct NavMesh::Impl {
  NavMeshPtr mesh;
  dtQueryFilter filter;
  // Per polygon of the single tile: its island, its area and its reference.
  std::vector<int> poly_island;
  std::vector<double> poly_area;
  std::vector<dtPolyRef> poly_ref;
  std::vector<double> island_radius;
  std::vector<double> island_area;
  int tile_index = 0;  // where Detour keeps the single tile

  mutable std::mutex pool_mutex;
  mutable std::vector<QueryPtr> pool;

  // Borrows a query object for the duration of one call.
  class Borrowed {
   public:
    explicit Borrowed(const Impl& impl) : impl_(impl) {
      std::lock_guard<std::mutex> lock(impl_.pool_mutex);
      if (!impl_.pool.empty()) {
        query_ = std::move(impl_.pool.back());
        impl_.pool.pop_back();
      }
      if (!query_) {
        query_.reset(dtAllocNavMeshQuery());
        if (!query_ || dtStatusFailed(query_->init(impl_.mesh.get(), kMaxQueryNodes)))
          throw Error("navmesh: cannot allocate a Detour query");
      }
    }
    ~Borrowed() {
      std::lock_guard<std::mutex> lock(impl_.pool_mutex);
      impl_.pool.push_back(std::move(query_));
    }
    dtNavMeshQuery* operator->() const { return query_.get(); }

   private:
    const Impl& impl_;
    QueryPtr query_;
  };

  const dtMeshTile* tile() const {
    return static_cast<const dtNavMesh*>(mesh.get())->getTile(tile_index);
  }

  int poly_index(dtPolyRef ref) const {
    unsigned int salt, it, ip;
    mesh->decodePolyId(ref, salt, it, ip);
    return static_cast<int>(ip);
  }

  // The nearest polygon and point; ref 0 when none is within the search box.
  std::pair<dtPolyRef, Vec3> nearest(const Borrowed& query, const Vec3& p) const {
    const auto pf = to_float(p);
    dtPolyRef ref = 0;
    float out[3] = {0, 0, 0};
    query->findNearestPoly(pf.data(), kSearchExtents, &filter, &ref, out);
    return {ref, to_vec(out)};
  }

  // Ground polygons the filter lets through (keep_heights clears the others' flag).
  static bool walkable(const dtPoly& poly) {
    return poly.getType() == DT_POLYTYPE_GROUND && (poly.flags & kWalkableFlag);
  }

  void compute_islands() {
    const dtMeshTile* t = tile();
    const int n = t->header->polyCount;
    poly_island.assign(n, -1);
    poly_area.assign(n, 0);
    poly_ref.resize(n);
    const dtPolyRef base = mesh->getPolyRefBase(t);
    for (int i = 0; i < n; ++i) {
      poly_ref[i] = base | static_cast<dtPolyRef>(i);
      const dtPoly& poly = t->polys[i];
      for (int k = 2; k < poly.vertCount; ++k) {
        const float* a = &t->verts[poly.verts[0] * 3];
        const float* b = &t->verts[poly.verts[k - 1] * 3];
        const float* c = &t->verts[poly.verts[k] * 3];
        poly_area[i] += std::abs(dtTriArea2D(a, b, c)) * 0.5;
      }
    }
    int islands = 0;
    for (int seed = 0; seed < n; ++seed) {
      if (poly_island[seed] >= 0 || !walkable(t->polys[seed])) continue;
      std::vector<int> stack = {seed};
      poly_island[seed] = islands;
      while (!stack.empty()) {
        const int i = stack.back();
        stack.pop_back();
        for (unsigned int l = t->polys[i].firstLink; l != DT_NULL_LINK; l = t->links[l].next) {
          const int j = poly_index(t->links[l].ref);
          if (poly_island[j] < 0 && walkable(t->polys[j]))
            poly_island[j] = islands, stack.push_back(j);
        }
      }
      ++islands;
    }
    island_radius.assign(islands, 0);
    island_area.assign(islands, 0);
    std::vector<Vec3> centroid(islands, Vec3::Zero());
    std::vector<int> count(islands, 0);
    for (int i = 0; i < n; ++i) {
      if (poly_island[i] < 0) continue;
      island_area[poly_island[i]] += poly_area[i];
      for (int k = 0; k < t->polys[i].vertCount; ++k) {
        centroid[poly_island[i]] += to_vec(&t->verts[t->polys[i].verts[k] * 3]);
        ++count[poly_island[i]];
      }
    }
    for (int k = 0; k < islands; ++k) centroid[k] /= std::max(1, count[k]);
    for (int i = 0; i < n; ++i) {
      if (poly_island[i] < 0) continue;
      for (int k = 0; k < t->polys[i].vertCount; ++k)
        island_radius[poly_island[i]] = std::max(
            island_radius[poly_island[i]],
            (to_vec(&t->verts[t->polys[i].verts[k] * 3]) - centroid[poly_island[i]]).norm());
    }
  }
};

NavMesh::NavMesh(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
NavMesh::NavMesh(NavMesh&&) noexcept = default;
NavMesh& NavMesh::operator=(NavMesh&&) noexcept = default;
NavMesh::~NavMesh() = default;

NavMesh NavMesh::build(const Scene& scene, const NavMeshSettings& s) {
  const std::string where = "navmesh of " + scene.plan.id + ": ";
  // Input: every triangle but the ceilings and the ground outside; only floors are walkable.
  std::vector<float> verts;
  std::vector<int> tris;
  std::vector<unsigned char> areas;
  const Mesh& mesh = scene.mesh;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const Surface surface = scene.surface_of_triangle(t);
    if (surface == Surface::ceiling || surface == Surface::ground) continue;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& p = mesh.positions[mesh.indices[3 * t + k]];
      tris.push_back(static_cast<int>(verts.size() / 3));
      verts.insert(verts.end(), {p.x(), p.y(), p.z()});
    }
    areas.push_back(surface == Surface::floor ? RC_WALKABLE_AREA : RC_NULL_AREA);
  }
  const int nverts = static_cast<int>(verts.size() / 3);
  const int ntris = static_cast<int>(tris.size() / 3);
  if (ntris == 0) throw Error(where + "the scene has no triangles");

  rcConfig cfg{};
  cfg.cs = static_cast<float>(s.cell_size);
  cfg.ch = static_cast<float>(s.cell_height);
  cfg.walkableSlopeAngle = static_cast<float>(s.agent_max_slope_deg);
  cfg.walkableHeight = static_cast<int>(std::ceil(s.agent_height / s.cell_height));
  cfg.walkableClimb = static_cast<int>(std::floor(s.agent_max_climb / s.cell_height));
  cfg.walkableRadius = static_cast<int>(std::ceil(s.agent_radius / s.cell_size));
  cfg.maxEdgeLen = static_cast<int>(s.edge_max_len / s.cell_size);
  cfg.maxSimplificationError = static_cast<float>(s.edge_max_error);
  cfg.minRegionArea = s.region_min_size * s.region_min_size;
  cfg.mergeRegionArea = s.region_merge_size * s.region_merge_size;
  cfg.maxVertsPerPoly = s.verts_per_poly;
  cfg.detailSampleDist =
      static_cast<float>(s.detail_sample_dist < 0.9 ? 0 : s.cell_size * s.detail_sample_dist);
  cfg.detailSampleMaxError = static_cast<float>(s.cell_height * s.detail_sample_max_error);
  rcCalcBounds(verts.data(), nverts, cfg.bmin, cfg.bmax);
  // Recast puts a span's top at the next cell boundary up. Starting the grid just under one
  // cell below the floor keeps the navmesh 1 cm above the floor instead of a whole cell.
  const float floor_y = cfg.bmin[1];
  cfg.bmin[1] = floor_y - cfg.ch + 0.01f;
  rcCalcGridSize(cfg.bmin, cfg.bmax, cfg.cs, &cfg.width, &cfg.height);

  RecastLog ctx;
  HeightfieldPtr solid(rcAllocHeightfield());
  if (!solid ||
      !rcCreateHeightfield(&ctx, *solid, cfg.width, cfg.height, cfg.bmin, cfg.bmax, cfg.cs, cfg.ch))
    throw Error(where + "cannot create the height field");
  // Slope marking first (as Habitat does), then only floors keep their walkable area.
  std::vector<unsigned char> slope_areas(ntris, 0);
  rcMarkWalkableTriangles(&ctx, cfg.walkableSlopeAngle, verts.data(), nverts, tris.data(), ntris,
                          slope_areas.data());
  for (int i = 0; i < ntris; ++i) areas[i] = std::min(areas[i], slope_areas[i]);
  if (!rcRasterizeTriangles(&ctx, verts.data(), nverts, tris.data(), areas.data(), ntris, *solid,
                            cfg.walkableClimb))
    throw Error(where + "cannot rasterise the scene");
  if (s.filter_low_hanging_obstacles)
    rcFilterLowHangingWalkableObstacles(&ctx, cfg.walkableClimb, *solid);
  if (s.filter_ledge_spans) rcFilterLedgeSpans(&ctx, cfg.walkableHeight, cfg.walkableClimb, *solid);
  if (s.filter_walkable_low_height_spans)
    rcFilterWalkableLowHeightSpans(&ctx, cfg.walkableHeight, *solid);
  // Recast merges a span with the one just below it and passes walkability up steps of one
  // cell, so the top of a bed frame and then of its mattress become walkable islands. Our
  // houses have one floor (the lowest geometry): nothing higher than a climb above it is
  // walkable.
  const int floor_cells = static_cast<int>(std::ceil((floor_y - cfg.bmin[1]) / cfg.ch));
  for (int i = 0; i < cfg.width * cfg.height; ++i)
    for (rcSpan* span = solid->spans[i]; span; span = span->next)
      if (span->area != RC_NULL_AREA &&
          static_cast<int>(span->smax) > floor_cells + cfg.walkableClimb)
        span->area = RC_NULL_AREA;

  CompactPtr chf(rcAllocCompactHeightfield());
  if (!chf || !rcBuildCompactHeightfield(&ctx, cfg.walkableHeight, cfg.walkableClimb, *solid, *chf))
    throw Error(where + "cannot build the compact height field");
  solid.reset();
  if (!rcErodeWalkableArea(&ctx, cfg.walkableRadius, *chf))
    throw Error(where + "cannot erode the walkable area");
  if (!rcBuildDistanceField(&ctx, *chf)) throw Error(where + "cannot build the distance field");
  if (!rcBuildRegions(&ctx, *chf, 0, cfg.minRegionArea, cfg.mergeRegionArea))
    throw Error(where + "cannot build watershed regions");
  ContoursPtr contours(rcAllocContourSet());
  if (!contours ||
      !rcBuildContours(&ctx, *chf, cfg.maxSimplificationError, cfg.maxEdgeLen, *contours))
    throw Error(where + "cannot build contours");
  PolyMeshPtr pmesh(rcAllocPolyMesh());
  if (!pmesh || !rcBuildPolyMesh(&ctx, *contours, cfg.maxVertsPerPoly, *pmesh))
    throw Error(where + "cannot build the polygon mesh");
  DetailPtr dmesh(rcAllocPolyMeshDetail());
  if (!dmesh || !rcBuildPolyMeshDetail(&ctx, *pmesh, *chf, cfg.detailSampleDist,
                                       cfg.detailSampleMaxError, *dmesh))
    throw Error(where + "cannot build the detail mesh");
  if (pmesh->npolys == 0) throw Error(where + "the scene has no walkable floor");
  for (int i = 0; i < pmesh->npolys; ++i)
    pmesh->flags[i] = pmesh->areas[i] == RC_WALKABLE_AREA ? kWalkableFlag : 0;

  dtNavMeshCreateParams params{};
  params.verts = pmesh->verts;
  params.vertCount = pmesh->nverts;
  params.polys = pmesh->polys;
  params.polyAreas = pmesh->areas;
  params.polyFlags = pmesh->flags;
  params.polyCount = pmesh->npolys;
  params.nvp = pmesh->nvp;
  params.detailMeshes = dmesh->meshes;
  params.detailVerts = dmesh->verts;
  params.detailVertsCount = dmesh->nverts;
  params.detailTris = dmesh->tris;
  params.detailTriCount = dmesh->ntris;
  params.walkableHeight = static_cast<float>(s.agent_height);
  params.walkableRadius = static_cast<float>(s.agent_radius);
  params.walkableClimb = static_cast<float>(s.agent_max_climb);
  rcVcopy(params.bmin, pmesh->bmin);
  rcVcopy(params.bmax, pmesh->bmax);
  params.cs = cfg.cs;
  params.ch = cfg.ch;
  params.buildBvTree = true;
  unsigned char* data = nullptr;
  int size = 0;
  if (!dtCreateNavMeshData(&params, &data, &size)) throw Error(where + "cannot create Detour data");

  auto impl = std::make_unique<Impl>();
  impl->mesh.reset(dtAllocNavMesh());
  if (!impl->mesh) {
    dtFree(data);
    throw Error(where + "cannot allocate the Detour navmesh");
  }
  if (dtStatusFailed(impl->mesh->init(data, size, DT_TILE_FREE_DATA))) {
    dtFree(data);
    throw Error(where + "cannot initialise the Detour navmesh");
  }
  impl->filter.setIncludeFlags(kWalkableFlag);
  impl->filter.setExcludeFlags(0);
  impl->compute_islands();
  return NavMesh(std::move(impl));
}

NavMesh NavMesh::from_detour_tiles(const DetourTiles& tiles, const std::string& source) {
  if (tiles.tiles.size() != 1)
    throw Error(source + ": " + std::to_string(tiles.tiles.size()) +
                " navmesh tiles; only single-tile navmeshes (as habitat-sim builds) are supported");
  const DetourTiles::Tile& tile = tiles.tiles.front();
  if (tile.data.size() < sizeof(dtMeshHeader))
    throw Error(source + ": navmesh tile of " + std::to_string(tile.data.size()) +
                " bytes is shorter than a Detour tile header");
  dtMeshHeader header;
  std::memcpy(&header, tile.data.data(), sizeof(header));
  if (header.magic != DT_NAVMESH_MAGIC) throw Error(source + ": navmesh tile is not Detour data");
  if (header.version != DT_NAVMESH_VERSION)
    throw Error(source + ": Detour tile version " + std::to_string(header.version) + ", expected " +
                std::to_string(DT_NAVMESH_VERSION));
  dtNavMeshParams params{};
  std::copy(tiles.origin.begin(), tiles.origin.end(), params.orig);
  params.tileWidth = tiles.tile_width;
  params.tileHeight = tiles.tile_height;
  params.maxTiles = tiles.max_tiles;
  params.maxPolys = tiles.max_polys;

  auto impl = std::make_unique<Impl>();
  impl->mesh.reset(dtAllocNavMesh());
  if (!impl->mesh || dtStatusFailed(impl->mesh->init(&params)))
    throw Error(source + ": Detour refuses the navmesh parameters");
  auto* data =
      static_cast<unsigned char*>(dtAlloc(static_cast<int>(tile.data.size()), DT_ALLOC_PERM));
  if (!data) throw Error(source + ": cannot allocate the navmesh tile");
  std::memcpy(data, tile.data.data(), tile.data.size());
  dtTileRef ref = 0;
  if (dtStatusFailed(impl->mesh->addTile(data, static_cast<int>(tile.data.size()),
                                         DT_TILE_FREE_DATA, tile.ref, &ref))) {
    dtFree(data);
    throw Error(source + ": Detour refuses the navmesh tile");
  }
  impl->tile_index = static_cast<int>(impl->mesh->decodePolyIdTile(ref));
  if (impl->tile()->header->polyCount == 0) throw Error(source + ": the navmesh has no polygons");
  impl->filter.setIncludeFlags(kWalkableFlag);
  impl->filter.setExcludeFlags(0);
  impl->compute_islands();
  return NavMesh(std::move(impl));
}

void NavMesh::keep_heights(double y_min, double y_max) {
  const dtMeshTile* t = impl_->tile();
  for (int i = 0; i < t->header->polyCount; ++i) {
    const dtPoly& poly = t->polys[i];
    bool inside = true;
    for (int k = 0; k < poly.vertCount; ++k) {
      const double y = t->verts[poly.verts[k] * 3 + 1];
      inside = inside && y >= y_min && y <= y_max;
    }
    if (!inside) impl_->mesh->setPolyFlags(impl_->poly_ref[i], poly.flags & ~kWalkableFlag);
  }
  impl_->compute_islands();
}

DetourTiles NavMesh::detour_tiles() const {
  const dtNavMesh& mesh = *impl_->mesh;
  const dtNavMeshParams* params = mesh.getParams();
  DetourTiles out;
  std::copy(params->orig, params->orig + 3, out.origin.begin());
  out.tile_width = params->tileWidth;
  out.tile_height = params->tileHeight;
  out.max_tiles = params->maxTiles;
  out.max_polys = params->maxPolys;
  for (int i = 0; i < mesh.getMaxTiles(); ++i) {
    const dtMeshTile* tile = mesh.getTile(i);
    if (!tile || !tile->header || tile->dataSize == 0) continue;
    out.tiles.push_back({static_cast<uint32_t>(mesh.getTileRef(tile)),
                         std::vector<unsigned char>(tile->data, tile->data + tile->dataSize)});
  }
  return out;
}

std::optional<Vec3> NavMesh::snap(const Vec3& p) const {
  Impl::Borrowed query(*impl_);
  const auto [ref, point] = impl_->nearest(query, p);
  if (!ref) return std::nullopt;
  return point;
}

bool NavMesh::is_navigable(const Vec3& p, double tolerance) const {
  const auto snapped = snap(p);
  if (!snapped) return false;
  const Vec3 d = *snapped - p;
  return std::hypot(d.x(), d.z()) <= tolerance && std::abs(d.y()) <= 0.5;
}

int NavMesh::island_count() const { return static_cast<int>(impl_->island_radius.size()); }

int NavMesh::island_of(const Vec3& p) const {
  Impl::Borrowed query(*impl_);
  const auto [ref, point] = impl_->nearest(query, p);
  return ref ? impl_->poly_island[impl_->poly_index(ref)] : -1;
}

double NavMesh::island_radius(int island) const { return impl_->island_radius.at(island); }
double NavMesh::island_area(int island) const { return impl_->island_area.at(island); }

Vec3 NavMesh::random_point(Rng& rng, int island) const {
  const Impl& m = *impl_;
  std::vector<double> weights(m.poly_area.size(), 0);
  for (size_t i = 0; i < weights.size(); ++i)
    if (m.poly_island[i] >= 0 && (island < 0 || m.poly_island[i] == island))
      weights[i] = m.poly_area[i];
  const size_t poly_index = rng.weighted(weights);
  const dtMeshTile* t = m.tile();
  const dtPoly& poly = t->polys[poly_index];
  std::vector<double> fan;
  for (int k = 2; k < poly.vertCount; ++k)
    fan.push_back(
        std::abs(dtTriArea2D(&t->verts[poly.verts[0] * 3], &t->verts[poly.verts[k - 1] * 3],
                             &t->verts[poly.verts[k] * 3])));
  const int k = 2 + static_cast<int>(rng.weighted(fan));
  const Vec3 a = to_vec(&t->verts[poly.verts[0] * 3]);
  const Vec3 b = to_vec(&t->verts[poly.verts[k - 1] * 3]);
  const Vec3 c = to_vec(&t->verts[poly.verts[k] * 3]);
  double u = rng.uniform(), v = rng.uniform();
  if (u + v > 1) u = 1 - u, v = 1 - v;
  Vec3 p = a + u * (b - a) + v * (c - a);
  float height = 0;
  const auto pf = to_float(p);
  Impl::Borrowed query(m);
  if (dtStatusSucceed(query->getPolyHeight(m.poly_ref[poly_index], pf.data(), &height)))
    p.y() = height;
  return p;
}

namespace {

// One Detour search (A* over polygons, then the string-pulled straight path) from s to e.
std::vector<Vec3> detour_path(dtNavMeshQuery* query, const dtQueryFilter& filter,
                              dtPolyRef start_ref, const Vec3& s, dtPolyRef end_ref,
                              const Vec3& e) {
  const auto sf = to_float(s), ef = to_float(e);
  std::vector<dtPolyRef> polys(kMaxPathPolys);
  int npolys = 0;
  const dtStatus status = query->findPath(start_ref, end_ref, sf.data(), ef.data(), &filter,
                                          polys.data(), &npolys, kMaxPathPolys);
  if (dtStatusFailed(status) || npolys == 0 || polys[npolys - 1] != end_ref) return {};
  std::vector<float> straight(3 * kMaxPathPolys);
  int npoints = 0;
  query->findStraightPath(sf.data(), ef.data(), polys.data(), npolys, straight.data(), nullptr,
                          nullptr, &npoints, kMaxPathPolys);
  std::vector<Vec3> points;
  for (int i = 0; i < npoints; ++i) points.push_back(to_vec(&straight[3 * i]));
  return points;
}

double polyline_length(const std::vector<Vec3>& points) {
  double length = 0;
  for (size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

}  // namespace

ShortestPath NavMesh::shortest_path(const Vec3& start, const Vec3& end) const {
  ShortestPath result;
  result.requested_start = start;
  result.requested_end = end;
  const Impl& m = *impl_;
  Impl::Borrowed query(m);
  const auto [start_ref, start_point] = m.nearest(query, start);
  const auto [end_ref, end_point] = m.nearest(query, end);
  if (!start_ref || !end_ref) return result;
  if (m.poly_island[m.poly_index(start_ref)] != m.poly_island[m.poly_index(end_ref)]) return result;
  // Detour's A* scores polygons by edge midpoints, so on large polygons it can pick a
  // corridor whose straightened path is several percent too long, and a different one in
  // each direction. Searching both ways and keeping the shorter makes the distance
  // symmetric and closer to the true geodesic.
  std::vector<Vec3> forward =
      detour_path(query.operator->(), m.filter, start_ref, start_point, end_ref, end_point);
  std::vector<Vec3> backward =
      detour_path(query.operator->(), m.filter, end_ref, end_point, start_ref, start_point);
  std::reverse(backward.begin(), backward.end());
  if (forward.empty() && backward.empty()) return result;
  const double forward_length = forward.empty() ? kUnreachable : polyline_length(forward);
  const double backward_length = backward.empty() ? kUnreachable : polyline_length(backward);
  result.points = forward_length <= backward_length ? std::move(forward) : std::move(backward);
  result.geodesic_distance = std::min(forward_length, backward_length);
  return result;
}

StepResult NavMesh::try_step(const Vec3& from, const Vec3& to) const {
  const Impl& m = *impl_;
  Impl::Borrowed query(m);
  const auto [ref, start] = m.nearest(query, from);
  if (!ref) return {from, true};
  // Work on the navmesh surface, whatever height the caller's points have.
  const Vec3 target = to + (start - from);
  const auto s = to_float(start), e = to_float(target);
  float result[3];
  dtPolyRef visited[16];
  int nvisited = 0;
  query->moveAlongSurface(ref, s.data(), e.data(), &m.filter, result, visited, &nvisited, 16);
  float height = result[1];
  if (nvisited > 0) query->getPolyHeight(visited[nvisited - 1], result, &height);
  Vec3 position = to_vec(result);
  position.y() = height;
  const double filtered = (position - start).squaredNorm();
  const double unfiltered = (target - start).squaredNorm();
  return {position, filtered + 1e-5 < unfiltered};
}

double NavMesh::distance_to_obstacle(const Vec3& p, double max_search) const {
  const Impl& m = *impl_;
  Impl::Borrowed query(m);
  const auto [ref, point] = m.nearest(query, p);
  if (!ref) return 0;
  const auto pf = to_float(point);
  float distance = static_cast<float>(max_search), hit[3], normal[3];
  query->findDistanceToWall(ref, pf.data(), static_cast<float>(max_search), &m.filter, &distance,
                            hit, normal);
  return distance;
}

std::vector<std::array<Vec3, 3>> NavMesh::triangles() const {
  std::vector<std::array<Vec3, 3>> out;
  const dtMeshTile* t = impl_->tile();
  for (int i = 0; i < t->header->polyCount; ++i) {
    const dtPoly& poly = t->polys[i];
    if (!Impl::walkable(poly)) continue;
    for (int k = 2; k < poly.vertCount; ++k)
      out.push_back({to_vec(&t->verts[poly.verts[0] * 3]), to_vec(&t->verts[poly.verts[k - 1] * 3]),
                     to_vec(&t->verts[poly.verts[k] * 3])});
  }
  return out;
}

int NavMesh::polygon_count() const { return impl_->tile()->header->polyCount; }

}  // namespace unscene
