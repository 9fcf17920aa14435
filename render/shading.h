// Procedural materials and lighting, written once in C++ (for the ray caster) and once in
// GLSL (for the rasteriser, render/gl_renderer.cpp) with the same formulas. Patterns are
// functions of planar texture coordinates in metres: tiles with grout, wood planks with
// grain, carpet speckle, stone slabs, wallpaper stripes, flat paint with a faint mottle.
// Light: ambient, one fixed sun-like direction and a headlight term, so walls facing away
// from the sun still read.
#pragma once

#include <Eigen/Core>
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

// Colour of rays that leave the house (through a window or the front door).
inline Eigen::Vector3f sky_color() { return {0.78f, 0.86f, 0.94f}; }

// The same functions in GLSL 3.30, for the fragment shader.
const char* shading_glsl();

}  // namespace unscene
