// Procedural materials and lighting, written once in C++ (for the ray caster) and once in
// GLSL (for the rasteriser, render/gl_renderer.cpp) with the same formulas. Patterns are
// functions of planar texture coordinates in metres: tiles with grout, wood planks with
// grain, carpet speckle, stone slabs, wallpaper stripes, flat paint with a faint mottle.
// Light: ambient, one fixed sun-like direction and a headlight term, so walls facing away
// from the sun still read. The ray caster shades eight pixels at once (shade_packet), with
// the scalar functions' operations in the same order, on vector registers.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace unscene {

// Texture kinds as the shaders number them.
enum class TextureKind {
  paint = 0,
  tile,
  wood,
  carpet,
  stone,
  wallpaper,
  fabric,
  metal,
  plastic,
  porcelain,
  glass
};
TextureKind texture_kind(const std::string& material_kind);

// Albedo in [0, 1] of a material at texture coordinates uv (metres).
Eigen::Vector3f albedo(TextureKind kind, const Eigen::Vector3f& color, const Eigen::Vector2f& uv);

// Lit colour given the surface normal and the unit direction from the surface to the eye.
Eigen::Vector3f shade(const Eigen::Vector3f& albedo, const Eigen::Vector3f& normal,
                      const Eigen::Vector3f& to_eye);

// The part of shade() that depends on the normal alone (ambient and sun), for a flat
// surface to compute once: shade() lights with sun_light(normal) + 0.3 |normal . to_eye|.
float sun_light(const Eigen::Vector3f& normal);

// Eight surface points at once, for the ray caster's packets (4 x 2 pixels): arrays over the
// lanes. Lane k of shade_packet's floats is, bit for bit,
// shade(albedo(kind[k], color_k, uv_k), normal_k, -ray_k.normalized()), and of its bytes the
// sensor's, std::lround(255 c) of each channel c clamped to [0, 1]: images do not change with
// the path that drew them. A packet costs one pass per texture kind among its lanes.
constexpr int kPacketLanes = 8;
struct SurfacePacket {
  TextureKind kind[kPacketLanes];
  float u[kPacketLanes], v[kPacketLanes];  // texture coordinates (metres)
  float color[3][kPacketLanes];
  float normal[3][kPacketLanes];
  float sun_light[kPacketLanes];  // sun_light(normal)
  float ray[3][kPacketLanes];     // from the eye to the point, of any length
};
// Shades the lanes whose bit is set in lanes (bit k for lane k); the other lanes are left
// unspecified, but their inputs must still be finite. It runs on the widest vectors the CPU
// has (on x86-64, AVX2's where present), or on the target's narrowest (SSE2's) if asked:
// the same results, which tests compare.
enum class PacketVectors { widest, baseline };
void shade_packet(const SurfacePacket& surfaces, unsigned lanes, uint8_t rgb[3][kPacketLanes],
                  PacketVectors vectors = PacketVectors::widest);
void shade_packet(const SurfacePacket& surfaces, unsigned lanes, float rgb[3][kPacketLanes],
                  PacketVectors vectors = PacketVectors::widest);

// Colour of rays that leave the house (through a window or the front door).
inline Eigen::Vector3f sky_color() { return {0.78f, 0.86f, 0.94f}; }

// The same functions in GLSL 3.30, for the fragment shader.
const char* shading_glsl();

}  // namespace unscene
