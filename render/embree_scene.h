// The scene's triangles in an Embree BVH, shared by the ray-cast renderer and the fog of
// war. The device and scene handles are owned here (RAII); Embree errors are reported
// through one device callback and become unscene::Error.
#pragma once

#include <memory>

#include "sim/scene.h"

struct RTCDeviceTy;
struct RTCSceneTy;

namespace unscene {

class EmbreeScene {
 public:
  explicit EmbreeScene(const Scene& scene);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCSceneTy* handle() const { return scene_; }
  const Scene& scene() const { return *source_; }

  // Distance along the unit direction to the first hit within max_distance, or max_distance.
  double cast(const Vec3& origin, const Vec3& direction, double max_distance) const;

 private:
  const Scene* source_;
  RTCDeviceTy* device_ = nullptr;
  RTCSceneTy* scene_ = nullptr;
};

}  // namespace unscene
