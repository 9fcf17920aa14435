#include "render/embree_scene.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>

#include "sim/error.h"
#include "sim/log.h"

namespace unscene {
namespace {

void report(void* message, RTCError code, const char* text) {
  if (code == RTC_ERROR_NONE) return;
  std::string& last = *static_cast<std::string*>(message);
  last = text ? text : "unknown error";
  log(Module::render).error("embree: {}", last);
}

thread_local std::string last_embree_error;

}  // namespace

EmbreeScene::EmbreeScene(const Scene& scene) : source_(&scene) {
  device_ = rtcNewDevice("threads=1");
  if (!device_)
    throw Error("embree: cannot create a device (error " +
                std::to_string(rtcGetDeviceError(nullptr)) + ")");
  rtcSetDeviceErrorFunction(device_, report, &last_embree_error);
  scene_ = rtcNewScene(device_);
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  const Mesh& mesh = scene.mesh;
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               mesh.positions.size()));
  auto* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), mesh.triangle_count()));
  if (!vertices || !indices) {
    rtcReleaseGeometry(geometry);
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    throw Error("embree: cannot allocate geometry buffers: " + last_embree_error);
  }
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = mesh.positions[i][k];
  for (size_t i = 0; i < mesh.indices.size(); ++i) indices[i] = mesh.indices[i];
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene_, geometry);
  rtcReleaseGeometry(geometry);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  rtcCommitScene(scene_);
  if (rtcGetDeviceError(device_) != RTC_ERROR_NONE) {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    throw Error("embree: cannot build the scene: " + last_embree_error);
  }
}

EmbreeScene::~EmbreeScene() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

double EmbreeScene::cast(const Vec3& o, const Vec3& d, double max_distance) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray.org_x = static_cast<float>(o.x()), rh.ray.org_y = static_cast<float>(o.y()),
  rh.ray.org_z = static_cast<float>(o.z());
  rh.ray.dir_x = static_cast<float>(d.x()), rh.ray.dir_y = static_cast<float>(d.y()),
  rh.ray.dir_z = static_cast<float>(d.z());
  rh.ray.tnear = 0;
  rh.ray.tfar = static_cast<float>(max_distance);
  rh.ray.mask = 0xFFFFFFFF;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &context, &rh);
  return rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? max_distance : rh.ray.tfar;
}

}  // namespace unscene
