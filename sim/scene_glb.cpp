#include "sim/scene_glb.h"

#include <tiny_gltf.h>

#include <cstring>
#include <sstream>

#include "sim/error.h"
#include "sim/io.h"

namespace unscene {
namespace {

template <class T>
size_t append(std::vector<unsigned char>& buffer, const T* data, size_t count) {
  // glTF accessors need 4-byte alignment.
  while (buffer.size() % 4) buffer.push_back(0);
  const size_t offset = buffer.size();
  buffer.resize(offset + count * sizeof(T));
  std::memcpy(buffer.data() + offset, data, count * sizeof(T));
  return offset;
}

int add_view(tinygltf::Model& model, size_t offset, size_t length, int target) {
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = offset;
  view.byteLength = length;
  view.target = target;
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size() - 1);
}

int add_accessor(tinygltf::Model& model, int view, int component, size_t count, int type,
                 std::vector<double> min = {}, std::vector<double> max = {}) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = component;
  a.count = count;
  a.type = type;
  a.minValues = std::move(min);
  a.maxValues = std::move(max);
  model.accessors.push_back(a);
  return static_cast<int>(model.accessors.size() - 1);
}

}  // namespace

void write_glb(const Scene& scene, const std::filesystem::path& path, GlbFrame frame) {
  Mesh mesh = scene.mesh;
  if (frame == GlbFrame::z_up) {
    // Habitat (x, y, z) is MP3D (x, z, -y): a rotation, so the winding is kept.
    for (auto* points : {&mesh.positions, &mesh.normals})
      for (Eigen::Vector3f& p : *points) p = Eigen::Vector3f(p.x(), -p.z(), p.y());
  }
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "unscene";
  model.buffers.resize(1);
  std::vector<unsigned char>& buffer = model.buffers[0].data;

  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (const auto& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const size_t positions_at = append(buffer, mesh.positions.data(), mesh.positions.size());
  const int positions = add_accessor(
      model,
      add_view(model, positions_at, mesh.positions.size() * 12, TINYGLTF_TARGET_ARRAY_BUFFER),
      TINYGLTF_COMPONENT_TYPE_FLOAT, mesh.positions.size(), TINYGLTF_TYPE_VEC3,
      {lo.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), hi.z()});
  const size_t normals_at = append(buffer, mesh.normals.data(), mesh.normals.size());
  const int normals = add_accessor(
      model, add_view(model, normals_at, mesh.normals.size() * 12, TINYGLTF_TARGET_ARRAY_BUFFER),
      TINYGLTF_COMPONENT_TYPE_FLOAT, mesh.normals.size(), TINYGLTF_TYPE_VEC3);

  tinygltf::Mesh gltf_mesh;
  gltf_mesh.name = scene.plan.id;
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    std::vector<uint32_t> indices;
    for (size_t t = 0; t < mesh.triangle_count(); ++t)
      if (mesh.triangle_material[t] == static_cast<int>(m))
        indices.insert(indices.end(), mesh.indices.begin() + 3 * t,
                       mesh.indices.begin() + 3 * t + 3);
    if (indices.empty()) continue;
    const size_t at = append(buffer, indices.data(), indices.size());
    tinygltf::Primitive primitive;
    primitive.attributes["POSITION"] = positions;
    primitive.attributes["NORMAL"] = normals;
    primitive.indices = add_accessor(
        model, add_view(model, at, indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
        TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, indices.size(), TINYGLTF_TYPE_SCALAR);
    primitive.material = static_cast<int>(model.materials.size());
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    gltf_mesh.primitives.push_back(primitive);

    const SceneMaterial& sm = scene.materials[m];
    tinygltf::Material material;
    material.name = sm.material.kind;
    material.pbrMetallicRoughness.baseColorFactor = {sm.material.color.x(), sm.material.color.y(),
                                                     sm.material.color.z(), 1.0};
    material.pbrMetallicRoughness.metallicFactor = sm.material.kind == "metal" ? 0.6 : 0.0;
    material.pbrMetallicRoughness.roughnessFactor = 0.8;
    model.materials.push_back(material);
  }
  model.meshes.push_back(gltf_mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = scene.plan.id;
  model.nodes.push_back(node);
  tinygltf::Scene gltf_scene;
  gltf_scene.nodes = {0};
  model.scenes.push_back(gltf_scene);
  model.defaultScene = 0;

  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, false, true))
    throw Error(path.string() + ": cannot encode glTF binary");
  write_file_atomic(path, out.str());
}

}  // namespace unscene
