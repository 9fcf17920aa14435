// The Embree renderer's packet shading against a straightforward reference: the scalar code
// it replaced (albedo() and shade() with std::floor and Eigen, called once per pixel), kept
// here as it was.
// Learned models are trained on these images, so the comparison is byte for byte, not with a
// tolerance.
#include <embree3/rtcore.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "render/embree_renderer.h"
#include "render/embree_scene.h"
#include "render/shading.h"
#include "sim/house.h"
#include "sim/house_generator.h"
#include "sim/random.h"

namespace unscene {
namespace {

using Vec3f = Eigen::Vector3f;
using Vec2f = Eigen::Vector2f;

// The materials as render/shading.cpp computed them, one point at a time.
namespace reference {

float hash2(int x, int y) {
  uint32_t h = static_cast<uint32_t>(x) * 374761393u + static_cast<uint32_t>(y) * 668265263u;
  h = (h ^ (h >> 13)) * 1274126177u;
  h ^= h >> 16;
  return static_cast<float>(h & 0xFFFFFFu) / 16777216.0f;
}

float fract(float v) { return v - std::floor(v); }
float smoothstep(float a, float b, float x) {
  const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

float noise(float x, float y) {
  const int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
  const float fx = x - ix, fy = y - iy;
  const float ux = fx * fx * (3 - 2 * fx), uy = fy * fy * (3 - 2 * fy);
  const float a = hash2(ix, iy), b = hash2(ix + 1, iy), c = hash2(ix, iy + 1),
              d = hash2(ix + 1, iy + 1);
  return a + (b - a) * ux + (c - a) * uy + (a - b - c + d) * ux * uy;
}

float grout(float u, float v, float size, float width) {
  const float gu = std::min(fract(u / size), 1 - fract(u / size)) * size;
  const float gv = std::min(fract(v / size), 1 - fract(v / size)) * size;
  return smoothstep(0, width, std::min(gu, gv));
}

Vec3f albedo(TextureKind kind, const Vec3f& color, const Vec2f& uv) {
  const float u = uv.x(), v = uv.y();
  float f = 1.0f;
  switch (kind) {
    case TextureKind::paint: f = 0.97f + 0.06f * noise(u * 4, v * 4); break;
    case TextureKind::tile: {
      const float cell =
          hash2(static_cast<int>(std::floor(u / 0.3f)), static_cast<int>(std::floor(v / 0.3f)));
      f = (0.93f + 0.1f * cell) * (0.55f + 0.45f * grout(u, v, 0.3f, 0.012f));
      break;
    }
    case TextureKind::wood: {
      const float plank = std::floor(v / 0.15f);
      const float offset = hash2(static_cast<int>(plank), 7) * 1.2f;
      const float along = u + offset;
      const float seam = std::min(fract(v / 0.15f), 1 - fract(v / 0.15f)) * 0.15f;
      const float joint = std::min(fract(along / 1.2f), 1 - fract(along / 1.2f)) * 1.2f;
      const float grain = 0.5f + 0.5f * std::sin(along * 40.0f + 6.0f * noise(along * 2, v * 20));
      f = (0.85f +
           0.2f * hash2(static_cast<int>(plank), static_cast<int>(std::floor(along / 1.2f)))) *
          (0.9f + 0.12f * grain) * (0.7f + 0.3f * smoothstep(0, 0.006f, std::min(seam, joint)));
      break;
    }
    case TextureKind::carpet:
      f = 0.88f + 0.16f * noise(u * 60, v * 60) + 0.06f * noise(u * 3, v * 3);
      break;
    case TextureKind::stone: {
      const float slab =
          hash2(static_cast<int>(std::floor(u / 0.6f)), static_cast<int>(std::floor(v / 0.6f)));
      f = (0.85f + 0.15f * slab + 0.1f * noise(u * 8, v * 8)) *
          (0.6f + 0.4f * grout(u, v, 0.6f, 0.008f));
      break;
    }
    case TextureKind::wallpaper: f = fract(u / 0.2f) < 0.5f ? 1.0f : 0.88f; break;
    case TextureKind::fabric: f = 0.92f + 0.1f * noise(u * 25, v * 25); break;
    default: f = 1.0f; break;
  }
  return (color * f).cwiseMin(1.0f).cwiseMax(0.0f);
}

Vec3f shade(const Vec3f& a, const Vec3f& n, const Vec3f& to_eye) {
  const Vec3f sun = Vec3f(0.4f, 0.8f, 0.3f).normalized();
  const float light = 0.35f + 0.4f * std::max(0.0f, n.dot(sun)) + 0.3f * std::abs(n.dot(to_eye));
  return (a * light).cwiseMin(1.0f);
}

uint8_t to_byte(float v) { return static_cast<uint8_t>(static_cast<double>(v) + 0.5); }

// EmbreeRenderer::render as it was: the same 4 x 2 packets, then one pixel at a time.
void render(const EmbreeScene& embree, const CameraSettings& c, const Pose& pose, Frame& frame) {
  const Mesh& m = embree.scene().mesh;
  frame.resize(c.width, c.height);
  const CameraFrame f = camera_frame(c, pose);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(32) RTCRayHit8 rh;
  alignas(32) int valid[8];
  const float max_depth = static_cast<float>(c.max_depth);
  for (int y0 = 0; y0 < c.height; y0 += 2)
    for (int x0 = 0; x0 < c.width; x0 += 4) {
      for (int k = 0; k < 8; ++k) {
        const int x = x0 + k % 4, y = y0 + k / 4;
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
      rtcIntersect8(valid, embree.handle(), &context, &rh);
      for (int k = 0; k < 8; ++k) {
        if (!valid[k]) continue;
        const int x = x0 + k % 4, y = y0 + k / 4;
        const size_t pixel = static_cast<size_t>(y) * c.width + x;
        Vec3f color = sky_color();
        float depth = 1.0f;
        if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
          const size_t t = rh.hit.primID[k];
          const Vec3f normal = m.normals[m.indices[3 * t]];
          const SceneMaterial& material = embree.scene().materials[m.triangle_material[t]];
          const Vec2f &uv0 = m.uvs[m.indices[3 * t]], &uv1 = m.uvs[m.indices[3 * t + 1]],
                      &uv2 = m.uvs[m.indices[3 * t + 2]];
          const float u = rh.hit.u[k], v = rh.hit.v[k];
          const Vec2f uv = (1 - u - v) * uv0 + u * uv1 + v * uv2;
          const Vec3f dir(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
          color = reference::shade(reference::albedo(texture_kind(material.material.kind),
                                                     material.material.color.cast<float>(), uv),
                                   normal, -dir.normalized());
          depth = std::min(rh.ray.tfar[k], max_depth) / max_depth;
        }
        for (int ch = 0; ch < 3; ++ch)
          frame.rgb[3 * pixel + ch] = to_byte(255.0f * std::clamp(color[ch], 0.0f, 1.0f));
        frame.depth[pixel] = depth;
      }
    }
}

}  // namespace reference

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Texture coordinates over a few rooms' extent, both signs, with exact multiples of the
// patterns' periods and signed zeros among them.
float random_coordinate(Rng& rng) {
  switch (rng.next() % 8) {
    case 0: return 0.0f;
    case 1: return -0.0f;
    case 2: return 0.15f * static_cast<float>(static_cast<int>(rng.next() % 200) - 100);
    case 3: return 0.3f * static_cast<float>(static_cast<int>(rng.next() % 100) - 50);
    default: return static_cast<float>(rng.uniform(-30, 30));
  }
}

TEST(EmbreeShading, AlbedoAndShadeMatchTheReference) {
  Rng rng(3);
  for (int i = 0; i < 200000; ++i) {
    const auto kind = static_cast<TextureKind>(i % 11);
    const Vec3f color = Vec3f::Random().cwiseAbs() * 1.2f;
    const Vec2f uv(random_coordinate(rng), random_coordinate(rng));
    const Vec3f a = albedo(kind, color, uv), b = reference::albedo(kind, color, uv);
    const Vec3f n = Vec3f::Random().normalized(), e = Vec3f::Random().normalized();
    const Vec3f s = shade(a, n, e), t = reference::shade(b, n, e);
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(same_bits(a[c], b[c])) << "kind " << i % 11 << " uv " << uv.transpose();
      ASSERT_TRUE(same_bits(s[c], t[c])) << "kind " << i % 11 << " uv " << uv.transpose();
    }
  }
}

// Bit for bit, on both vector paths: the widest the CPU has and the baseline one.
TEST(EmbreeShading, PacketsMatchShadeOfAlbedoLaneByLane) {
  Rng rng(5);
  for (int i = 0; i < 50000; ++i) {
    SurfacePacket s;
    Vec3f color[kPacketLanes], normal[kPacketLanes], ray[kPacketLanes];
    // Every other packet has one kind only, as most of a frame's do.
    const int kinds = i % 2 == 0 ? 1 : 1 + static_cast<int>(rng.next() % 4);
    const int first = static_cast<int>(rng.next() % 11);
    for (int k = 0; k < kPacketLanes; ++k) {
      s.kind[k] = static_cast<TextureKind>((first + rng.next() % kinds) % 11);
      s.u[k] = random_coordinate(rng), s.v[k] = random_coordinate(rng);
      color[k] = Vec3f::Random().cwiseAbs() * 1.2f;
      normal[k] = Vec3f::Random().normalized();
      ray[k] = Vec3f::Random() * 3;
      s.sun_light[k] = sun_light(normal[k]);
      for (int c = 0; c < 3; ++c)
        s.color[c][k] = color[k][c], s.normal[c][k] = normal[k][c], s.ray[c][k] = ray[k][c];
    }
    const unsigned lanes = i % 3 == 0 ? 0xFFu : static_cast<unsigned>(rng.next() % 255 + 1);
    for (const PacketVectors vectors : {PacketVectors::widest, PacketVectors::baseline}) {
      float colors[3][kPacketLanes];
      uint8_t bytes[3][kPacketLanes];
      shade_packet(s, lanes, colors, vectors);
      shade_packet(s, lanes, bytes, vectors);
      for (int k = 0; k < kPacketLanes; ++k) {
        if (!(lanes >> k & 1u)) continue;
        const Vec3f expected =
            reference::shade(reference::albedo(s.kind[k], color[k], Vec2f(s.u[k], s.v[k])),
                             normal[k], -ray[k].normalized());
        for (int c = 0; c < 3; ++c) {
          ASSERT_TRUE(same_bits(colors[c][k], expected[c]))
              << "packet " << i << " lane " << k << " baseline "
              << (vectors != PacketVectors::widest);
          ASSERT_EQ(bytes[c][k], reference::to_byte(255.0f * std::clamp(expected[c], 0.0f, 1.0f)))
              << "packet " << i << " lane " << k << " baseline "
              << (vectors != PacketVectors::widest);
        }
      }
    }
  }
}

// Whole frames: generated houses, random poses on the navmesh, square and ragged cameras
// (tiles cut by the image's edges), one thread and two; every byte and every depth bit.
TEST(EmbreeShading, FramesMatchTheReferenceRenderer) {
  const int kSizes[][2] = {{128, 128}, {75, 50}};
  for (int h = 0; h < 3; ++h) {
    const auto house = House::build(generate_house(Split::val, 21, h));
    const EmbreeScene scene(house->scene);
    for (const auto& [width, height] : kSizes)
      for (int threads = 1; threads <= 2; ++threads) {
        CameraSettings camera;
        camera.width = width, camera.height = height, camera.threads = threads;
        EmbreeRenderer renderer(house->scene, camera);
        Rng rng(100 * h + threads);
        Frame fast, slow;
        for (int i = 0; i < 20; ++i) {
          const Pose pose{house->navmesh.random_point(rng), rng.uniform(-M_PI, M_PI)};
          renderer.render(pose, fast);
          reference::render(scene, camera, pose, slow);
          ASSERT_EQ(fast.rgb, slow.rgb) << "house " << h << " pose " << i;
          ASSERT_EQ(0, std::memcmp(fast.depth.data(), slow.depth.data(),
                                   fast.depth.size() * sizeof(float)))
              << "house " << h << " pose " << i;
        }
      }
  }
}

}  // namespace
}  // namespace unscene
