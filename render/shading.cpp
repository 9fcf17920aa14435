#include "render/shading.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#if defined(__x86_64__)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace unscene {
namespace {

using Vec3f = Eigen::Vector3f;

// The formulas are written once, as templates over the number type: float for one point
// (albedo, shade), vectors of 4 or 8 floats for the lanes of a packet (shade_packet), with
// GCC's vector extensions, whose operators, comparisons and ?: act lane by lane with the same
// IEEE operations as on a float. The packet runs on 4-float vectors, which every SIMD target
// has, or on 8-float ones where the CPU has AVX2 (on vectors wider than the target's, GCC
// lowers some operations lane by lane). What differs between the types is overloaded here.
using Float4 = float __attribute__((vector_size(16)));
using Int4 = int32_t __attribute__((vector_size(16)));
using Uint4 = uint32_t __attribute__((vector_size(16)));
using Double4 = double __attribute__((vector_size(32)));
// The AVX2 path relies on GCC's flatten compiling the inlined templates for the caller's
// target; clang checks each function against its own target, and takes the 4-float path.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define UNSCENE_SHADING_AVX2
// The functions of vectors take them by reference: passed by value, an 8-float vector
// outside AVX2 code makes GCC note an ABI change, a note no pragma silences. The warning for
// returning one is silenced here. Both concern functions private to this file, all inlined
// into the AVX2 entry point.
#pragma GCC diagnostic ignored "-Wpsabi"
using Float8 = float __attribute__((vector_size(32)));
using Int8 = int32_t __attribute__((vector_size(32)));
using Uint8 = uint32_t __attribute__((vector_size(32)));
#endif

// The lane count and the vector types of the same lanes as V, for every vector type V.
template <int N, typename F, typename I, typename U>
struct Vectors {
  static constexpr int kLanes = N;
  using Float = F;
  using Int = I;
  using Uint = U;
};
template <typename V>
struct LanesOf;
template <>
struct LanesOf<Float4> : Vectors<4, Float4, Int4, Uint4> {};
template <>
struct LanesOf<Int4> : LanesOf<Float4> {};
template <>
struct LanesOf<Uint4> : LanesOf<Float4> {};
#if defined(UNSCENE_SHADING_AVX2)
template <>
struct LanesOf<Float8> : Vectors<8, Float8, Int8, Uint8> {};
template <>
struct LanesOf<Int8> : LanesOf<Float8> {};
template <>
struct LanesOf<Uint8> : LanesOf<Float8> {};
#endif

int to_int(float x) { return static_cast<int>(x); }
template <typename F>
typename LanesOf<F>::Int to_int(const F& x) {
  return __builtin_convertvector(x, typename LanesOf<F>::Int);
}
float to_float(int x) { return static_cast<float>(x); }
template <typename I>
typename LanesOf<I>::Float to_float(const I& x) {
  return __builtin_convertvector(x, typename LanesOf<I>::Float);
}
uint32_t to_unsigned(int x) { return static_cast<uint32_t>(x); }
template <typename I>
typename LanesOf<I>::Uint to_unsigned(const I& x) {
  return __builtin_convertvector(x, typename LanesOf<I>::Uint);
}
// Of a value below 2^24: exact either way, the vector's through signed int (SSE2 has no
// unsigned conversion).
float small_to_float(uint32_t x) { return static_cast<float>(x); }
template <typename U>
typename LanesOf<U>::Float small_to_float(const U& x) {
  return to_float(__builtin_convertvector(x, typename LanesOf<U>::Int));
}

template <typename To, typename From>
To same_bits(const From& x) {
  static_assert(sizeof(To) == sizeof(From));
  To y;
  std::memcpy(&y, &x, sizeof y);
  return y;
}
float abs_value(float x) { return std::fabs(x); }
template <typename F>
F abs_value(const F& x) {
  return same_bits<F>(same_bits<typename LanesOf<F>::Int>(x) & 0x7FFFFFFF);
}
float copysign_of(float magnitude, float sign) { return std::copysign(magnitude, sign); }
template <typename F>
F copysign_of(const F& magnitude, const F& sign) {
  using I = typename LanesOf<F>::Int;
  return same_bits<F>((same_bits<I>(magnitude) & 0x7FFFFFFF) | (same_bits<I>(sign) & ~0x7FFFFFFF));
}
float sine(float x) { return std::sin(x); }
template <typename F>
F sine(const F& x) {  // the library's sinf in every lane, so that wood does not change
  F y = x;
  for (int k = 0; k < LanesOf<F>::kLanes; ++k) y[k] = std::sin(y[k]);
  return y;
}
Float4 square_root(Float4 x) {
#if defined(__SSE2__)
  return _mm_sqrt_ps(x);
#else
  for (int k = 0; k < 4; ++k) x[k] = std::sqrt(x[k]);
  return x;
#endif
}
#if defined(UNSCENE_SHADING_AVX2)
__attribute__((target("avx2"))) Float8 square_root(Float8 x) { return _mm256_sqrt_ps(x); }
#endif

// std::min and std::max, the same argument picked on ties and NaN.
template <typename A, typename B>
A min_of(const A& a, const B& b) {
  return b < a ? b : a;
}
template <typename A, typename B>
A max_of(const A& a, const B& b) {
  return a < b ? b : a;
}
// A constant of the number type.
template <typename F>
F constant(float c) {
  return F{} + c;
}

// The kinds from metal on have no pattern (a factor of 1): a packet shades them in one pass.
constexpr int kPlainKind = static_cast<int>(TextureKind::metal);

// Integer hash to [0, 1), identical to the GLSL one (32-bit unsigned arithmetic), in two
// steps: hash_mix of kHashX x + kHashY y.
constexpr uint32_t kHashX = 374761393u, kHashY = 668265263u;
template <typename U>
auto hash_mix(const U& x) {
  U h = (x ^ (x >> 13)) * 1274126177u;
  h ^= h >> 16;
  return small_to_float(h & 0xFFFFFFu) / 16777216.0f;
}
template <typename I, typename J>
auto hash2(const I& x, const J& y) {
  return hash_mix(to_unsigned(x) * kHashX + to_unsigned(y) * kHashY);
}

// std::floor without SSE4.1's rounding instruction, so that it vectorises: below 2^23 in
// magnitude, truncate and step down below a negative non-integer, keeping the sign
// (floor(-0) is -0); larger floats are whole already. Equal to std::floor for every float
// (all 2^32 were compared when this was written).
template <typename F>
F floor_of(const F& x) {
  const auto small = abs_value(x) < 8388608.0f;
  const F a = small ? x : F{};
  const F t = to_float(to_int(a));
  return small ? copysign_of(t > a ? t - 1.0f : t, x) : x;
}
// static_cast<int>(std::floor(x)) wherever that is defined (|x| < 2^31), in fewer steps:
// truncate, then one less below a negative non-integer (a true vector lane is -1).
int floor_int(float x) {
  const int t = static_cast<int>(x);
  return static_cast<float>(t) > x ? t - 1 : t;
}
template <typename F>
typename LanesOf<F>::Int floor_int(const F& x) {
  const auto t = to_int(x);
  return t + (to_float(t) > x);
}
template <typename F>
F fract(const F& v) {
  return v - floor_of(v);
}
// std::clamp.
template <typename F>
F clamp_of(const F& x, float low, float high) {
  return x < low ? low : (high < x ? high : x);
}
template <typename F>
F smoothstep(float a, float b, const F& x) {
  const F t = clamp_of((x - a) / (b - a), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

// Value noise on a unit lattice.
template <typename F>
F noise(const F& x, const F& y) {
  const auto ix = floor_int(x), iy = floor_int(y);
  const F fx = x - to_float(ix), fy = y - to_float(iy);
  const F ux = fx * fx * (3.0f - 2.0f * fx), uy = fy * fy * (3.0f - 2.0f * fy);
  // hash2 at the four corners, from two products: (x + 1) k = x k + k modulo 2^32.
  const auto hx = to_unsigned(ix) * kHashX, hy = to_unsigned(iy) * kHashY;
  const F a = hash_mix(hx + hy), b = hash_mix(hx + kHashX + hy), c = hash_mix(hx + (hy + kHashY)),
          d = hash_mix(hx + kHashX + (hy + kHashY));
  return a + (b - a) * ux + (c - a) * uy + (a - b - c + d) * ux * uy;
}

// Distance-to-grout factor: 0 in the grout line, 1 inside a tile.
template <typename F>
F grout(const F& u, const F& v, float size, float width) {
  const F gu = min_of(fract(u / size), 1.0f - fract(u / size)) * size;
  const F gv = min_of(fract(v / size), 1.0f - fract(v / size)) * size;
  return smoothstep(0.0f, width, min_of(gu, gv));
}

// The pattern's brightness factor at (u, v); albedo is colour times factor.
template <typename F>
F factor(TextureKind kind, const F& u, const F& v) {
  switch (kind) {
    case TextureKind::paint: return 0.97f + 0.06f * noise(u * 4.0f, v * 4.0f);
    case TextureKind::tile: {
      const F cell = hash2(floor_int(u / 0.3f), floor_int(v / 0.3f));
      return (0.93f + 0.1f * cell) * (0.55f + 0.45f * grout(u, v, 0.3f, 0.012f));
    }
    case TextureKind::wood: {
      const auto plank = floor_int(v / 0.15f);
      const F offset = hash2(plank, 7) * 1.2f;
      const F along = u + offset;
      const F seam = min_of(fract(v / 0.15f), 1.0f - fract(v / 0.15f)) * 0.15f;
      const F joint = min_of(fract(along / 1.2f), 1.0f - fract(along / 1.2f)) * 1.2f;
      const F grain = 0.5f + 0.5f * sine(along * 40.0f + 6.0f * noise(along * 2.0f, v * 20.0f));
      return (0.85f + 0.2f * hash2(plank, floor_int(along / 1.2f))) * (0.9f + 0.12f * grain) *
             (0.7f + 0.3f * smoothstep(0.0f, 0.006f, min_of(seam, joint)));
    }
    case TextureKind::carpet:
      return 0.88f + 0.16f * noise(u * 60.0f, v * 60.0f) + 0.06f * noise(u * 3.0f, v * 3.0f);
    case TextureKind::stone: {
      const F slab = hash2(floor_int(u / 0.6f), floor_int(v / 0.6f));
      return (0.85f + 0.15f * slab + 0.1f * noise(u * 8.0f, v * 8.0f)) *
             (0.6f + 0.4f * grout(u, v, 0.6f, 0.008f));
    }
    case TextureKind::wallpaper:
      return fract(u / 0.2f) < 0.5f ? constant<F>(1.0f) : constant<F>(0.88f);
    case TextureKind::fabric: return 0.92f + 0.1f * noise(u * 25.0f, v * 25.0f);
    default: return constant<F>(1.0f);
  }
}

// Albedo of one colour channel given the factor, then lit: albedo() and shade() per channel.
template <typename F>
F albedo_channel(const F& color, const F& factor) {
  return max_of(min_of(color * factor, 1.0f), 0.0f);
}
template <typename F>
F lit(const F& albedo, const F& light) {
  return min_of(albedo * light, 1.0f);
}
template <typename F>
F light_of(const F& sun_light, const F& normal_dot_eye) {
  return sun_light + 0.3f * abs_value(normal_dot_eye);
}

// A colour channel as a sensor's byte, std::lround(255 c) of c clamped to [0, 1]: 0.5 added
// in double (exact there) and truncated.
Int4 to_byte(Float4 c) {
  const Float4 scaled = 255.0f * clamp_of(c, 0.0f, 1.0f);
  return __builtin_convertvector(__builtin_convertvector(scaled, Double4) + 0.5, Int4);
}

// A packet's bytes of one channel, each value in [0, 255], from its vectors.
void store_bytes(const Int4 bytes[2], uint8_t* out) {
#if defined(__SSE2__)
  const __m128i words = _mm_packs_epi32((__m128i)bytes[0], (__m128i)bytes[1]);
  _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packus_epi16(words, words));
#else
  for (int k = 0; k < 8; ++k) out[k] = static_cast<uint8_t>(bytes[k / 4][k % 4]);
#endif
}

#if defined(UNSCENE_SHADING_AVX2)
// The same through two halves (AVX2 converts four floats to doubles at a time).
struct Float4x2 {
  Float4 half[2];
};
struct Int4x2 {
  Int4 half[2];
};
Int8 to_byte(const Float8& c) {
  const Float4x2 halves = same_bits<Float4x2>(c);
  return same_bits<Int8>(Int4x2{{to_byte(halves.half[0]), to_byte(halves.half[1])}});
}
void store_bytes(const Int8 bytes[1], uint8_t* out) {
  store_bytes(same_bits<Int4x2>(bytes[0]).half, out);
}
#endif

// A packet's channel, from its vectors, as bytes or as shade()'s floats.
template <typename F, int N>
void store_channel(const F (&color)[N], uint8_t* out) {
  typename LanesOf<F>::Int bytes[N];
  for (int i = 0; i < N; ++i) bytes[i] = to_byte(color[i]);
  store_bytes(bytes, out);
}
template <typename F, int N>
void store_channel(const F (&color)[N], float* out) {
  std::memcpy(out, color, sizeof color);
}

Float4 load(const float* p, Float4) {
  Float4 x;
  std::memcpy(&x, p, sizeof x);
  return x;
}
#if defined(UNSCENE_SHADING_AVX2)
// As two loads of four: the renderer fills a packet's arrays four floats at a time (its
// baseline's vectors), and one load across two recent stores waits for both to retire.
__attribute__((target("avx2"))) Float8 load(const float* p, Float8) {
  return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(p)), _mm_loadu_ps(p + 4), 1);
}
#endif
template <typename F>
F load(const float* p) {
  return load(p, F{});
}

// The pattern factors of a vector's worth of lanes from `first` on, one pass per kind.
template <typename F>
F factors(const SurfacePacket& s, unsigned lanes, int first) {
  constexpr int kLanes = LanesOf<F>::kLanes;
  auto kind_of = [&](int k) { return std::min(static_cast<int>(s.kind[first + k]), kPlainKind); };
  unsigned kinds = 0;  // a bit per kind among the lanes
  for (int k = 0; k < kLanes; ++k) kinds |= (lanes >> (first + k) & 1u) << kind_of(k);
  const F u = load<F>(s.u + first), v = load<F>(s.v + first);
  if ((kinds & (kinds - 1)) == 0)  // one kind, or none
    return kinds == 0 ? F{} : factor(static_cast<TextureKind>(__builtin_ctz(kinds)), u, v);
  typename LanesOf<F>::Int kind;
  for (int k = 0; k < kLanes; ++k) kind[k] = kind_of(k);
  F f{};
  for (unsigned rest = kinds; rest != 0; rest &= rest - 1) {
    const int one = __builtin_ctz(rest);
    f = kind == one ? factor(static_cast<TextureKind>(one), u, v) : f;
  }
  return f;
}

// shade()'s light of the lanes from `first` on, to_eye = -ray.normalized(); the dot product
// and the squared norm in Eigen's order, a sum of three being x + (y + z).
template <typename F>
F lights(const SurfacePacket& s, int first) {
  F ray[3], normal[3];
  for (int c = 0; c < 3; ++c)
    ray[c] = load<F>(s.ray[c] + first), normal[c] = load<F>(s.normal[c] + first);
  const F squared = ray[0] * ray[0] + (ray[1] * ray[1] + ray[2] * ray[2]);
  const F norm = square_root(squared);
  F to_eye[3];
  for (int c = 0; c < 3; ++c) to_eye[c] = squared > 0.0f ? -(ray[c] / norm) : -ray[c];
  return light_of(load<F>(s.sun_light + first),
                  normal[0] * to_eye[0] + (normal[1] * to_eye[1] + normal[2] * to_eye[2]));
}

template <typename F, typename Out>
void shade_packet_in(const SurfacePacket& s, unsigned lanes, Out rgb[3][kPacketLanes]) {
  constexpr int kLanes = LanesOf<F>::kLanes, kVectors = kPacketLanes / kLanes;
  // The lights first: their divisions are the longest chain, independent of the rest.
  F light[kVectors], f[kVectors];
  for (int i = 0; i < kVectors; ++i) light[i] = lights<F>(s, kLanes * i);
  for (int i = 0; i < kVectors; ++i) f[i] = factors<F>(s, lanes, kLanes * i);
  for (int c = 0; c < 3; ++c) {
    F color[kVectors];
    for (int i = 0; i < kVectors; ++i)
      color[i] = lit(albedo_channel(load<F>(s.color[c] + kLanes * i), f[i]), light[i]);
    store_channel(color, rgb[c]);
  }
}

// The entry points, each with everything it calls inlined (flatten), so that the AVX2 one
// compiles all of it for AVX2 (without FMA: the operations stay those of the scalar code).
template <typename Out>
__attribute__((flatten)) void shade_packet_4(const SurfacePacket& s, unsigned lanes,
                                             Out rgb[3][kPacketLanes]) {
  shade_packet_in<Float4>(s, lanes, rgb);
}
#if defined(UNSCENE_SHADING_AVX2)
template <typename Out>
__attribute__((target("avx2"), flatten)) void shade_packet_8(const SurfacePacket& s, unsigned lanes,
                                                             Out rgb[3][kPacketLanes]) {
  shade_packet_in<Float8>(s, lanes, rgb);
}
#endif

#if defined(UNSCENE_SHADING_AVX2)
bool cpu_has_avx2() {
  static const bool avx2 = (__builtin_cpu_init(), __builtin_cpu_supports("avx2"));
  return avx2;
}
#endif

template <typename Out>
void shade_packet_on([[maybe_unused]] PacketVectors vectors, const SurfacePacket& s, unsigned lanes,
                     Out rgb[3][kPacketLanes]) {
#if defined(UNSCENE_SHADING_AVX2)
  if (vectors == PacketVectors::widest && cpu_has_avx2()) return shade_packet_8(s, lanes, rgb);
#endif
  shade_packet_4(s, lanes, rgb);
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
  const float f = factor(kind, uv.x(), uv.y());
  return {albedo_channel(color.x(), f), albedo_channel(color.y(), f), albedo_channel(color.z(), f)};
}

float sun_light(const Vec3f& n) {
  const Vec3f sun = Vec3f(0.4f, 0.8f, 0.3f).normalized();
  return 0.35f + 0.4f * std::max(0.0f, n.dot(sun));
}

Vec3f shade(const Vec3f& a, const Vec3f& n, const Vec3f& to_eye) {
  const float light = light_of(sun_light(n), n.dot(to_eye));
  return {lit(a.x(), light), lit(a.y(), light), lit(a.z(), light)};
}

void shade_packet(const SurfacePacket& surfaces, unsigned lanes, uint8_t rgb[3][kPacketLanes],
                  PacketVectors vectors) {
  shade_packet_on(vectors, surfaces, lanes, rgb);
}

void shade_packet(const SurfacePacket& surfaces, unsigned lanes, float rgb[3][kPacketLanes],
                  PacketVectors vectors) {
  shade_packet_on(vectors, surfaces, lanes, rgb);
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
