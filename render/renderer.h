// The sensor back-ends: an OSMesa rasteriser ("gl") and an Embree ray caster ("embree"),
// with the same camera (render/camera.h) and materials (render/shading.h). RendererSensors
// adapts either to sim's Sensors interface, so Env fills observations without sim ever
// including render/.
#pragma once

#include <memory>
#include <string>

#include "render/camera.h"
#include "sim/observation.h"
#include "sim/scene.h"

namespace unscene {

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual void render(const Pose& pose, Frame& frame) = 0;
  virtual const CameraSettings& camera() const = 0;
};

// "gl" or "embree"; throws Error for an unknown name or a back-end that fails to start.
std::unique_ptr<Renderer> make_renderer(const std::string& name, const Scene& scene,
                                        const CameraSettings& camera);

class RendererSensors : public Sensors {
 public:
  explicit RendererSensors(std::unique_ptr<Renderer> renderer) : renderer_(std::move(renderer)) {}
  void render(const Scene& scene, const Pose& pose, Observation& observation) override;

 private:
  std::unique_ptr<Renderer> renderer_;
  Frame frame_;
};

}  // namespace unscene
