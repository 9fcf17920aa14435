// The Embree back-end: primary rays in packets of eight (4 x 2 pixel tiles, rtcIntersect8),
// each shaded as a whole (shade_packet, render/shading.h); with more than one thread, row
// bands are split across threads. Depth is the ray parameter, since rays have a unit forward
// component.
#pragma once

#include <memory>

#include "render/embree_scene.h"
#include "render/renderer.h"
#include "render/shading.h"

struct RTCRayHit8;

namespace unscene {

class EmbreeRenderer : public Renderer {
 public:
  EmbreeRenderer(const Scene& scene, const CameraSettings& camera);
  void render(const Pose& pose, Frame& frame) override;
  const CameraSettings& camera() const override { return camera_; }
  // The same rays with nothing but the intersection: the benchmark's raw ceiling.
  // Returns the number of hits so the work cannot be optimised away.
  int intersect_only(const Pose& pose) const;

 private:
  // What shading needs of a triangle, gathered once: flat, so normal and sun term are
  // constant across it.
  struct TriangleShading {
    Eigen::Vector3f normal;
    Eigen::Vector3f color;
    TextureKind kind;
    float sun_light;  // sun_light(normal)
    Eigen::Vector2f uv0, uv1, uv2;
  };
  void render_rows(const CameraFrame& f, int row0, int row1, Frame& frame) const;
  // The shading inputs of a packet's lanes whose bit is set in hits (finite ones elsewhere).
  void gather_surfaces(const RTCRayHit8& rh, unsigned hits, SurfacePacket& surfaces) const;

  const Scene& scene_;
  CameraSettings camera_;
  EmbreeScene embree_;
  std::vector<TriangleShading> triangles_;
};

}  // namespace unscene
