#include "render/renderer.h"

#include "render/embree_renderer.h"
#include "render/gl_renderer.h"
#include "sim/error.h"

namespace unscene {

std::unique_ptr<Renderer> make_renderer(const std::string& name, const Scene& scene,
                                        const CameraSettings& camera) {
  if (name == "gl") return std::make_unique<GlRenderer>(scene, camera);
  if (name == "embree") return std::make_unique<EmbreeRenderer>(scene, camera);
  throw Error("unknown renderer '" + name + "' (known: gl, embree)");
}

void RendererSensors::render(const Scene&, const Pose& pose, Observation& observation) {
  renderer_->render(pose, frame_);
  observation.width = frame_.width;
  observation.height = frame_.height;
  observation.rgb = frame_.rgb;
  observation.depth = frame_.depth;
}

}  // namespace unscene
