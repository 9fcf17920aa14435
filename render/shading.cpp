#include "render/shading.h"

#include <algorithm>
#include <cmath>

namespace unscene {
namespace {

using Vec3f = Eigen::Vector3f;

// Integer hash to [0, 1), identical to the GLSL one (32-bit unsigned arithmetic).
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

// Value noise on a unit lattice.
float noise(float x, float y) {
  const int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
  const float fx = x - ix, fy = y - iy;
  const float ux = fx * fx * (3 - 2 * fx), uy = fy * fy * (3 - 2 * fy);
  const float a = hash2(ix, iy), b = hash2(ix + 1, iy), c = hash2(ix, iy + 1),
              d = hash2(ix + 1, iy + 1);
  return a + (b - a) * ux + (c - a) * uy + (a - b - c + d) * ux * uy;
}

// Distance-to-grout factor: 0 in the grout line, 1 inside a tile.
float grout(float u, float v, float size, float width) {
  const float gu = std::min(fract(u / size), 1 - fract(u / size)) * size;
  const float gv = std::min(fract(v / size), 1 - fract(v / size)) * size;
  return smoothstep(0, width, std::min(gu, gv));
}

}  // namespace

TextureKind texture_kind(const std::string& k) {
  static const char* kNames[] = {"paint",  "tile",  "wood",    "carpet",    "stone", "wallpaper",
                                 "fabric", "metal", "plastic", "porcelain", "glass"};
  for (int i = 0; i < 11; ++i)
    if (k == kNames[i]) return static_cast<TextureKind>(i);
  return TextureKind::paint;
}

Vec3f albedo(TextureKind kind, const Vec3f& color, const Eigen::Vector2f& uv) {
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

const char* shading_glsl() {
  return R"(
float hash2(int x, int y) {
  uint h = uint(x) * 374761393u + uint(y) * 668265263u;
  h = (h ^ (h >> 13u)) * 1274126177u;
  h = h ^ (h >> 16u);
  return float(h & 0xFFFFFFu) / 16777216.0;
}
float vnoise(float x, float y) {
  int ix = int(floor(x)), iy = int(floor(y));
  float fx = x - float(ix), fy = y - float(iy);
  float ux = fx * fx * (3.0 - 2.0 * fx), uy = fy * fy * (3.0 - 2.0 * fy);
  float a = hash2(ix, iy), b = hash2(ix + 1, iy), c = hash2(ix, iy + 1), d = hash2(ix + 1, iy + 1);
  return a + (b - a) * ux + (c - a) * uy + (a - b - c + d) * ux * uy;
}
float grout(float u, float v, float size, float width) {
  float gu = min(fract(u / size), 1.0 - fract(u / size)) * size;
  float gv = min(fract(v / size), 1.0 - fract(v / size)) * size;
  return smoothstep(0.0, width, min(gu, gv));
}
vec3 albedo(int kind, vec3 color, vec2 uv) {
  float u = uv.x, v = uv.y, f = 1.0;
  if (kind == 0) f = 0.97 + 0.06 * vnoise(u * 4.0, v * 4.0);
  else if (kind == 1) {
    float cell = hash2(int(floor(u / 0.3)), int(floor(v / 0.3)));
    f = (0.93 + 0.1 * cell) * (0.55 + 0.45 * grout(u, v, 0.3, 0.012));
  } else if (kind == 2) {
    float plank = floor(v / 0.15);
    float along = u + hash2(int(plank), 7) * 1.2;
    float seam = min(fract(v / 0.15), 1.0 - fract(v / 0.15)) * 0.15;
    float joint = min(fract(along / 1.2), 1.0 - fract(along / 1.2)) * 1.2;
    float grain = 0.5 + 0.5 * sin(along * 40.0 + 6.0 * vnoise(along * 2.0, v * 20.0));
    f = (0.85 + 0.2 * hash2(int(plank), int(floor(along / 1.2)))) * (0.9 + 0.12 * grain) *
        (0.7 + 0.3 * smoothstep(0.0, 0.006, min(seam, joint)));
  } else if (kind == 3) f = 0.88 + 0.16 * vnoise(u * 60.0, v * 60.0) + 0.06 * vnoise(u * 3.0, v * 3.0);
  else if (kind == 4) {
    float slab = hash2(int(floor(u / 0.6)), int(floor(v / 0.6)));
    f = (0.85 + 0.15 * slab + 0.1 * vnoise(u * 8.0, v * 8.0)) * (0.6 + 0.4 * grout(u, v, 0.6, 0.008));
  } else if (kind == 5) f = fract(u / 0.2) < 0.5 ? 1.0 : 0.88;
  else if (kind == 6) f = 0.92 + 0.1 * vnoise(u * 25.0, v * 25.0);
  return clamp(color * f, 0.0, 1.0);
}
vec3 shade(vec3 a, vec3 n, vec3 to_eye) {
  vec3 sun = normalize(vec3(0.4, 0.8, 0.3));
  float light = 0.35 + 0.4 * max(0.0, dot(n, sun)) + 0.3 * abs(dot(n, to_eye));
  return min(a * light, vec3(1.0));
}
)";
}

}  // namespace unscene
