#include "render/embree_renderer.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <thread>

#include "render/shading.h"

namespace unscene {

EmbreeRenderer::EmbreeRenderer(const Scene& scene, const CameraSettings& camera)
    : scene_(scene), camera_(camera), embree_(scene) {
  check_camera(camera);
  const Mesh& m = scene.mesh;
  triangles_.resize(m.triangle_count());
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const SceneMaterial& material = scene.materials[m.triangle_material[t]];
    TriangleShading& s = triangles_[t];
    s.normal = m.normals[m.indices[3 * t]];
    s.color = material.material.color.cast<float>();
    s.kind = texture_kind(material.material.kind);
    s.uv0 = m.uvs[m.indices[3 * t]], s.uv1 = m.uvs[m.indices[3 * t + 1]],
    s.uv2 = m.uvs[m.indices[3 * t + 2]];
  }
}

namespace {

constexpr int kTileW = 4, kTileH = 2;

// std::lround of a value in [0, 255], without the library call: v + 0.5 is exact in double,
// and truncation is the floor for values at least 0, so the bytes are lround's.
inline uint8_t to_byte(float v) { return static_cast<uint8_t>(static_cast<double>(v) + 0.5); }

// Fills a packet with the rays of one 4 x 2 tile; pixels outside the image are invalid.
void fill_packet(const CameraFrame& f, const CameraSettings& c, int x0, int y0, RTCRayHit8& rh,
                 int valid[8]) {
  for (int k = 0; k < 8; ++k) {
    const int x = x0 + k % kTileW, y = y0 + k / kTileW;
    valid[k] = (x < c.width && y < c.height) ? -1 : 0;
    const Vec3 d = pixel_ray(f, c, std::min(x, c.width - 1), std::min(y, c.height - 1));
    rh.ray.org_x[k] = static_cast<float>(f.eye.x());
    rh.ray.org_y[k] = static_cast<float>(f.eye.y());
    rh.ray.org_z[k] = static_cast<float>(f.eye.z());
    rh.ray.dir_x[k] = static_cast<float>(d.x());
    rh.ray.dir_y[k] = static_cast<float>(d.y());
    rh.ray.dir_z[k] = static_cast<float>(d.z());
    rh.ray.tnear[k] = 0.0f;
    rh.ray.tfar[k] = 1e4f;
    rh.ray.time[k] = 0.0f;
    rh.ray.mask[k] = 0xFFFFFFFF;
    rh.ray.id[k] = k;
    rh.ray.flags[k] = 0;
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
  }
}

}  // namespace

void EmbreeRenderer::render_rows(const CameraFrame& f, int row0, int row1, Frame& frame) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(32) RTCRayHit8 rh;
  alignas(32) int valid[8];
  const float max_depth = static_cast<float>(camera_.max_depth);
  const Eigen::Vector3f sky = sky_color();
  for (int y0 = row0; y0 < row1; y0 += kTileH)
    for (int x0 = 0; x0 < camera_.width; x0 += kTileW) {
      fill_packet(f, camera_, x0, y0, rh, valid);
      for (int k = 0; k < 8; ++k)
        if (y0 + k / kTileW >= row1) valid[k] = 0;
      rtcIntersect8(valid, embree_.handle(), &context, &rh);
      for (int k = 0; k < 8; ++k) {
        if (!valid[k]) continue;
        const int x = x0 + k % kTileW, y = y0 + k / kTileW;
        const size_t pixel = static_cast<size_t>(y) * camera_.width + x;
        Eigen::Vector3f color = sky;
        float depth = 1.0f;
        if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
          const TriangleShading& s = triangles_[rh.hit.primID[k]];
          const float u = rh.hit.u[k], v = rh.hit.v[k];
          const Eigen::Vector2f uv = (1 - u - v) * s.uv0 + u * s.uv1 + v * s.uv2;
          const Eigen::Vector3f dir(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
          color = shade(albedo(s.kind, s.color, uv), s.normal, -dir.normalized());
          depth = std::min(rh.ray.tfar[k], max_depth) / max_depth;
        }
        for (int c = 0; c < 3; ++c)
          frame.rgb[3 * pixel + c] = to_byte(255.0f * std::clamp(color[c], 0.0f, 1.0f));
        frame.depth[pixel] = depth;
      }
    }
}

void EmbreeRenderer::render(const Pose& pose, Frame& frame) {
  frame.resize(camera_.width, camera_.height);
  const CameraFrame f = camera_frame(camera_, pose);
  const int threads = std::min(camera_.threads, (camera_.height + kTileH - 1) / kTileH);
  if (threads <= 1) {
    render_rows(f, 0, camera_.height, frame);
    return;
  }
  // Bands of whole tile rows, one per thread.
  const int tile_rows = (camera_.height + kTileH - 1) / kTileH;
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    const int r0 = kTileH * (tile_rows * t / threads),
              r1 = std::min(camera_.height, kTileH * (tile_rows * (t + 1) / threads));
    pool.emplace_back([this, &f, r0, r1, &frame] { render_rows(f, r0, r1, frame); });
  }
  for (auto& t : pool) t.join();
}

int EmbreeRenderer::intersect_only(const Pose& pose) const {
  const CameraFrame f = camera_frame(camera_, pose);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(32) RTCRayHit8 rh;
  alignas(32) int valid[8];
  int hits = 0;
  for (int y0 = 0; y0 < camera_.height; y0 += kTileH)
    for (int x0 = 0; x0 < camera_.width; x0 += kTileW) {
      fill_packet(f, camera_, x0, y0, rh, valid);
      rtcIntersect8(valid, embree_.handle(), &context, &rh);
      for (int k = 0; k < 8; ++k) hits += valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    }
  return hits;
}

}  // namespace unscene
