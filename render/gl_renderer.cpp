#include "render/gl_renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdlib>
#include <string>

#include "render/shading.h"
#include "sim/error.h"

namespace unscene {
namespace {

constexpr float kNear = 0.05f;
constexpr float kFar = 100.0f;

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
layout(location = 3) in vec3 color;
layout(location = 4) in float kind;
uniform mat4 view_projection;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out vec3 v_color;
flat out int v_kind;
void main() {
  v_world = position;
  v_normal = normal;
  v_uv = uv;
  v_color = color;
  v_kind = int(kind + 0.5);
  gl_Position = view_projection * vec4(position, 1.0);
}
)";

const char* kFragmentHead = R"(#version 330 core
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_color;
flat in int v_kind;
uniform vec3 eye;
out vec4 out_color;
)";

const char* kFragmentMain = R"(
void main() {
  vec3 to_eye = normalize(eye - v_world);
  out_color = vec4(shade(albedo(v_kind, v_color, v_uv), normalize(v_normal), to_eye), 1.0);
}
)";

// No context current in this thread: OSMesa's documented way to unbind.
void release_current() { OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0); }

GLuint compile(GLenum type, const std::string& source) {
  const GLuint shader = glCreateShader(type);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    throw Error(std::string("opengl: shader does not compile: ") + log);
  }
  return shader;
}

}  // namespace

struct GlRenderer::Context {
  OSMesaContext context = nullptr;
  std::vector<uint8_t> color;  // OSMesa's RGBA buffer, bottom row first
  GLuint program = 0, vao = 0, vbo = 0;
  GLint view_projection = -1, eye = -1;
  GLsizei vertices = 0;

  void make_current(int w, int h) {
    if (!OSMesaMakeCurrent(context, color.data(), GL_UNSIGNED_BYTE, w, h))
      throw Error("osmesa: cannot make the context current");
  }
  ~Context() {
    if (!context) return;
    if (OSMesaMakeCurrent(context, color.data(), GL_UNSIGNED_BYTE, 1, 1)) {
      if (vbo) glDeleteBuffers(1, &vbo);
      if (vao) glDeleteVertexArrays(1, &vao);
      if (program) glDeleteProgram(program);
      release_current();
    }
    OSMesaDestroyContext(context);
  }
};

// Holds the context current for one call and releases it on the way out, thrown or not.
// A context left current in a thread after the call is what crashed the web viewer (issue
// 15): another thread rendering with it, or destroying it, left the first thread holding a
// dangling current context, which its next OSMesaMakeCurrent flushed (SIGSEGV).
class GlRenderer::Current {
 public:
  Current(Context& gl, int w, int h) { gl.make_current(w, h); }
  ~Current() { release_current(); }
  Current(const Current&) = delete;
  Current& operator=(const Current&) = delete;
};

GlRenderer::GlRenderer(const Scene& scene, const CameraSettings& camera)
    : camera_(camera), gl_(new Context) {
  check_camera(camera);
  // llvmpipe reads its thread count once per process, at the first context: 0 rasterises
  // in the calling thread (one core), which is what the benchmarks and CI want.
  const std::string threads = camera.threads <= 1 ? "0" : std::to_string(camera.threads);
  ::setenv("LP_NUM_THREADS", threads.c_str(), 0);
  const int attributes[] = {OSMESA_FORMAT,
                            OSMESA_RGBA,
                            OSMESA_DEPTH_BITS,
                            24,
                            OSMESA_STENCIL_BITS,
                            0,
                            OSMESA_ACCUM_BITS,
                            0,
                            OSMESA_PROFILE,
                            OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION,
                            3,
                            OSMESA_CONTEXT_MINOR_VERSION,
                            3,
                            0};
  gl_->context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (!gl_->context) throw Error("osmesa: cannot create an OpenGL 3.3 core context");
  gl_->color.assign(static_cast<size_t>(camera.width) * camera.height * 4, 0);
  const Current current(*gl_, camera.width, camera.height);
  OSMesaPixelStore(OSMESA_Y_UP, 1);

  const GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader);
  const GLuint fs =
      compile(GL_FRAGMENT_SHADER, std::string(kFragmentHead) + shading_glsl() + kFragmentMain);
  gl_->program = glCreateProgram();
  glAttachShader(gl_->program, vs);
  glAttachShader(gl_->program, fs);
  glLinkProgram(gl_->program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint linked = 0;
  glGetProgramiv(gl_->program, GL_LINK_STATUS, &linked);
  if (!linked) throw Error("opengl: shader program does not link");
  gl_->view_projection = glGetUniformLocation(gl_->program, "view_projection");
  gl_->eye = glGetUniformLocation(gl_->program, "eye");

  // Interleaved: position 3, normal 3, uv 2, colour 3, kind 1.
  const Mesh& m = scene.mesh;
  std::vector<float> data;
  data.reserve(m.indices.size() * 12);
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const SceneMaterial& material = scene.materials[m.triangle_material[t]];
    const float kind = static_cast<float>(texture_kind(material.material.kind));
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = m.indices[3 * t + k];
      data.insert(data.end(), {m.positions[i].x(), m.positions[i].y(), m.positions[i].z(),
                               m.normals[i].x(), m.normals[i].y(), m.normals[i].z(), m.uvs[i].x(),
                               m.uvs[i].y(), static_cast<float>(material.material.color.x()),
                               static_cast<float>(material.material.color.y()),
                               static_cast<float>(material.material.color.z()), kind});
    }
  }
  gl_->vertices = static_cast<GLsizei>(data.size() / 12);
  glGenVertexArrays(1, &gl_->vao);
  glBindVertexArray(gl_->vao);
  glGenBuffers(1, &gl_->vbo);
  glBindBuffer(GL_ARRAY_BUFFER, gl_->vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(),
               GL_STATIC_DRAW);
  const GLsizei stride = 12 * sizeof(float);
  const int sizes[] = {3, 3, 2, 3, 1};
  size_t offset = 0;
  for (GLuint a = 0; a < 5; ++a) {
    glEnableVertexAttribArray(a);
    glVertexAttribPointer(a, sizes[a], GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offset * sizeof(float)));
    offset += sizes[a];
  }
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  if (glGetError() != GL_NO_ERROR) throw Error("opengl: cannot upload the scene");
}

GlRenderer::~GlRenderer() = default;

void GlRenderer::read_back(Frame& frame) {
  glFinish();
  frame.resize(camera_.width, camera_.height);
  GLint width = 0, height = 0, bytes = 0;
  void* buffer = nullptr;
  if (!OSMesaGetDepthBuffer(gl_->context, &width, &height, &bytes, &buffer) || !buffer)
    throw Error("osmesa: no depth buffer");
  const uint32_t max_z = bytes == 2 ? 0xFFFFu : 0xFFFFFFu;
  const float max_depth = static_cast<float>(camera_.max_depth);
  for (int y = 0; y < camera_.height; ++y) {
    const int source_row = camera_.height - 1 - y;  // OSMesa keeps the bottom row first
    const uint8_t* rgba = gl_->color.data() + static_cast<size_t>(source_row) * camera_.width * 4;
    uint8_t* rgb = frame.rgb.data() + static_cast<size_t>(y) * camera_.width * 3;
    float* depth = frame.depth.data() + static_cast<size_t>(y) * camera_.width;
    for (int x = 0; x < camera_.width; ++x) {
      rgb[3 * x] = rgba[4 * x], rgb[3 * x + 1] = rgba[4 * x + 1], rgb[3 * x + 2] = rgba[4 * x + 2];
      const size_t i = static_cast<size_t>(source_row) * width + x;
      const uint32_t z = bytes == 2 ? static_cast<const uint16_t*>(buffer)[i]
                                    : static_cast<const uint32_t*>(buffer)[i];
      if (z >= max_z) {
        depth[x] = 1.0f;
        continue;
      }
      const float ndc = 2.0f * static_cast<float>(z) / static_cast<float>(max_z) - 1.0f;
      const float eye_z = 2.0f * kNear * kFar / (kFar + kNear - ndc * (kFar - kNear));
      depth[x] = std::min(eye_z, max_depth) / max_depth;
    }
  }
}

void GlRenderer::render(const Pose& pose, Frame& frame) {
  const Current current(*gl_, camera_.width, camera_.height);
  const CameraFrame f = camera_frame(camera_, pose);
  Eigen::Matrix4f view = Eigen::Matrix4f::Identity();
  const Eigen::Vector3f r = f.right.cast<float>(), u = f.up.cast<float>(),
                        b = (-f.forward).cast<float>();
  const Eigen::Vector3f eye = f.eye.cast<float>();
  view.block<1, 3>(0, 0) = r.transpose(), view(0, 3) = -r.dot(eye);
  view.block<1, 3>(1, 0) = u.transpose(), view(1, 3) = -u.dot(eye);
  view.block<1, 3>(2, 0) = b.transpose(), view(2, 3) = -b.dot(eye);
  Eigen::Matrix4f projection = Eigen::Matrix4f::Zero();
  projection(0, 0) = static_cast<float>(1.0 / f.tan_half_h);
  projection(1, 1) = static_cast<float>(1.0 / f.tan_half_v);
  projection(2, 2) = -(kFar + kNear) / (kFar - kNear);
  projection(2, 3) = -2.0f * kFar * kNear / (kFar - kNear);
  projection(3, 2) = -1.0f;
  const Eigen::Matrix4f vp = projection * view;  // column-major, as OpenGL wants

  glViewport(0, 0, camera_.width, camera_.height);
  const Eigen::Vector3f sky = sky_color();
  glClearColor(sky.x(), sky.y(), sky.z(), 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glUseProgram(gl_->program);
  glUniformMatrix4fv(gl_->view_projection, 1, GL_FALSE, vp.data());
  glUniform3f(gl_->eye, eye.x(), eye.y(), eye.z());
  glBindVertexArray(gl_->vao);
  glDrawArrays(GL_TRIANGLES, 0, gl_->vertices);
  read_back(frame);
}

void GlRenderer::empty_frame(Frame& frame) {
  const Current current(*gl_, camera_.width, camera_.height);
  glViewport(0, 0, camera_.width, camera_.height);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  read_back(frame);
}

}  // namespace unscene
