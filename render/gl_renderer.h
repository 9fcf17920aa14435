// The OpenGL back-end, rasterised on the CPU by Mesa's llvmpipe through OSMesa: no display
// and no GPU needed. One OpenGL 3.3 core context per renderer (RAII), the scene in one
// vertex buffer (flat-shaded vertices carry their material), the shading of
// render/shading.h in the fragment shader. Colour and depth are read straight from the
// OSMesa buffers; depth is linearised from the 24-bit z-buffer.
//
// Threads: a renderer may be created, used and destroyed in any threads, one call at a time
// (the caller serialises calls on one renderer; different renderers run in parallel). Its
// context is current only during a call and released before the call returns, so no thread
// is ever left holding another thread's, or a destroyed, context.
#pragma once

#include <memory>

#include "render/renderer.h"

namespace unscene {

class GlRenderer : public Renderer {
 public:
  // Throws Error when OSMesa cannot create the context or a shader fails to compile.
  GlRenderer(const Scene& scene, const CameraSettings& camera);
  ~GlRenderer() override;
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  void render(const Pose& pose, Frame& frame) override;
  const CameraSettings& camera() const override { return camera_; }
  // Clear, no geometry, then the same readback: the benchmark's raw ceiling.
  void empty_frame(Frame& frame);

 private:
  struct Context;
  class Current;
  void read_back(Frame& frame);

  CameraSettings camera_;
  std::unique_ptr<Context> gl_;
};

}  // namespace unscene
