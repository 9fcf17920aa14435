#include "render/embree_renderer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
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
    s.sun_light = sun_light(s.normal);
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

void EmbreeRenderer::gather_surfaces(const RTCRayHit8& rh, unsigned hits, SurfacePacket& s) const {
  const unsigned first = rh.hit.primID[__builtin_ctz(hits)];
  bool one_triangle = true;
  for (int k = 0; k < kPacketLanes; ++k)
    one_triangle &= !(hits >> k & 1u) || rh.hit.primID[k] == first;
  // Texture coordinates (1 - u - v) uv0 + u uv1 + v uv2, in Eigen's order.
  if (one_triangle) {  // as most packets are: the loops vectorise
    const TriangleShading& t = triangles_[first];
    std::fill(s.kind, s.kind + kPacketLanes, t.kind);
    std::fill(s.sun_light, s.sun_light + kPacketLanes, t.sun_light);
    for (int c = 0; c < 3; ++c) {
      std::fill(s.color[c], s.color[c] + kPacketLanes, t.color[c]);
      std::fill(s.normal[c], s.normal[c] + kPacketLanes, t.normal[c]);
    }
    // A lane that missed keeps an earlier packet's barycentrics (render_rows zeroes them
    // first), finite like all of shade_packet's inputs.
    for (int k = 0; k < kPacketLanes; ++k) {
      const float u = rh.hit.u[k], v = rh.hit.v[k], w = 1 - u - v;
      s.u[k] = w * t.uv0.x() + u * t.uv1.x() + v * t.uv2.x();
      s.v[k] = w * t.uv0.y() + u * t.uv1.y() + v * t.uv2.y();
    }
  } else {  // a lane that missed takes the first hit's triangle, at a vertex
    for (int k = 0; k < kPacketLanes; ++k) {
      const bool hit = hits >> k & 1u;
      const TriangleShading& t = triangles_[hit ? rh.hit.primID[k] : first];
      const float u = hit ? rh.hit.u[k] : 0.0f, v = hit ? rh.hit.v[k] : 0.0f, w = 1 - u - v;
      s.u[k] = w * t.uv0.x() + u * t.uv1.x() + v * t.uv2.x();
      s.v[k] = w * t.uv0.y() + u * t.uv1.y() + v * t.uv2.y();
      s.kind[k] = t.kind;
      s.sun_light[k] = t.sun_light;
      for (int c = 0; c < 3; ++c) {
        s.color[c][k] = t.color[c];
        s.normal[c][k] = t.normal[c];
      }
    }
  }
  std::memcpy(s.ray[0], rh.ray.dir_x, sizeof s.ray[0]);
  std::memcpy(s.ray[1], rh.ray.dir_y, sizeof s.ray[1]);
  std::memcpy(s.ray[2], rh.ray.dir_z, sizeof s.ray[2]);
}

void EmbreeRenderer::render_rows(const CameraFrame& f, int row0, int row1, Frame& frame) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(32) RTCRayHit8 rh{};
  alignas(32) int valid[8];
  alignas(32) SurfacePacket surfaces;
  alignas(32) uint8_t bytes[3][kPacketLanes] = {};
  alignas(32) float depth[kPacketLanes];
  const float max_depth = static_cast<float>(camera_.max_depth);
  uint8_t sky[3];
  for (int c = 0; c < 3; ++c) sky[c] = to_byte(255.0f * std::clamp(sky_color()[c], 0.0f, 1.0f));
  const int width = camera_.width;
  uint8_t* const rgb = frame.rgb.data();  // a byte store may alias anything: no reloads
  float* const depth_of_pixel = frame.depth.data();
  for (int y0 = row0; y0 < row1; y0 += kTileH)
    for (int x0 = 0; x0 < width; x0 += kTileW) {
      fill_packet(f, camera_, x0, y0, rh, valid);
      for (int k = 0; k < 8; ++k)
        if (y0 + k / kTileW >= row1) valid[k] = 0;
      rtcIntersect8(valid, embree_.handle(), &context, &rh);
      unsigned hits = 0;
      for (int k = 0; k < 8; ++k)
        if (valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) hits |= 1u << k;
      if (hits != 0) {
        gather_surfaces(rh, hits, surfaces);
        shade_packet(surfaces, hits, bytes);
      }
      for (int k = 0; k < 8; ++k) {
        const bool hit = hits >> k & 1u;
        depth[k] = hit ? std::min(rh.ray.tfar[k], max_depth) / max_depth : 1.0f;
        for (int c = 0; c < 3; ++c) bytes[c][k] = hit ? bytes[c][k] : sky[c];
      }
      for (int k = 0; k < 8; ++k) {
        if (!valid[k]) continue;
        const size_t pixel = static_cast<size_t>(y0 + k / kTileW) * width + x0 + k % kTileW;
        for (int c = 0; c < 3; ++c) rgb[3 * pixel + c] = bytes[c][k];
        depth_of_pixel[pixel] = depth[k];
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
