#include "renderer.h"
#include "constants.h"

#include "gl_api.h"  // every gl* call goes through the current context's table

#include <cmath>
#include <cstdio>
#include <cstring>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "colormap.h"
#include "overlay.h"

namespace millviz {

CameraPreset camera_preset_from_name(const std::string& name) {
  if (name == "side") return CameraPreset::Side;
  if (name == "oblique") return CameraPreset::Oblique;
  if (name == "axial") return CameraPreset::Axial;
  throw RenderError("camera '" + name + "' is unknown; accepted: side, oblique, axial");
}

namespace {

// Lighting shared by every shaded surface: ambient + Lambert + Blinn-Phong, light fixed in view space.
const char* kLighting = R"(
vec3 shade(vec3 base, vec3 n, vec3 view_dir, float spec) {
  vec3 l = normalize(vec3(-0.35, 0.55, 0.75));
  vec3 h = normalize(l - view_dir);
  float diff = max(dot(n, l), 0.0);
  float s = pow(max(dot(n, h), 0.0), 40.0) * spec;
  return base * (0.32 + 0.68 * diff) + vec3(s);
}
)";

// Instanced billboard perpendicular to the view ray through the sphere centre, 5 % wider than the sphere
// so that the perspective silhouette fits inside it.
const char* kSphereVs = R"(#version 330 core
layout(location = 0) in vec2 corner;
layout(location = 1) in vec3 centre;
layout(location = 2) in float scalar;
uniform mat4 view;
uniform mat4 proj;
uniform float radius;
out vec3 v_pos;
flat out vec3 v_centre;
flat out float v_scalar;
void main() {
  vec3 c = (view * vec4(centre, 1.0)).xyz;
  vec3 w = normalize(c);
  vec3 u = normalize(abs(w.y) < 0.99 ? cross(w, vec3(0.0, 1.0, 0.0)) : cross(w, vec3(1.0, 0.0, 0.0)));
  vec3 v = cross(u, w);
  vec3 p = c + 1.05 * radius * (corner.x * u + corner.y * v);
  v_pos = p;
  v_centre = c;
  v_scalar = scalar;
  gl_Position = proj * vec4(p, 1.0);
}
)";

// Ray-sphere intersection in view space with the stable discriminant: r^2 - |c - (c.d) d|^2 (the distance
// of the centre from the ray), instead of (c.d)^2 - (|c|^2 - r^2), which cancels catastrophically in
// single precision when r / |c| ~ 3e-3 (speckles).
const char* kSphereFs = R"(#version 330 core
in vec3 v_pos;
flat in vec3 v_centre;
flat in float v_scalar;
uniform mat4 proj;
uniform float radius;
uniform sampler2D cmap;
out vec4 colour;
vec3 shade(vec3 base, vec3 n, vec3 view_dir, float spec);
void main() {
  vec3 d = normalize(v_pos);
  float b = dot(v_centre, d);
  vec3 h = v_centre - b * d;
  float disc = radius * radius - dot(h, h);
  if (disc < 0.0) discard;
  float t = b - sqrt(disc);
  vec3 p = t * d;
  vec3 n = (p - v_centre) / radius;
  vec4 clip = proj * vec4(p, 1.0);
  gl_FragDepth = 0.5 * (clip.z / clip.w) + 0.5;
  vec3 base = texture(cmap, vec2(clamp(v_scalar, 0.0, 1.0) * (10.0 / 11.0) + 0.5 / 11.0, 0.5)).rgb;
  colour = vec4(shade(base, n, d, 0.25), 1.0);
}
)";

const char* kMeshVs = R"(#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 model;
uniform mat4 view;
uniform mat4 proj;
out vec3 v_pos;
out vec3 v_normal;
void main() {
  vec4 p = view * model * vec4(pos, 1.0);
  v_pos = p.xyz;
  v_normal = mat3(view) * mat3(model) * normal;
  gl_Position = proj * p;
}
)";

const char* kMeshFs = R"(#version 330 core
in vec3 v_pos;
in vec3 v_normal;
uniform vec4 base;
uniform float spec;
uniform float flip;  // -1: light the inside of a surface (back faces of the vial)
out vec4 colour;
vec3 shade(vec3 base, vec3 n, vec3 view_dir, float spec);
void main() {
  if (flip == 0.0) {  // unlit lines
    colour = base;
    return;
  }
  vec3 n = normalize(v_normal) * flip;
  colour = vec4(shade(base.rgb, n, normalize(v_pos), spec), base.a);
}
)";


GLuint compile(GLenum type, const std::string& src) {
  GLuint s = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(s, 1, &p, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw RenderError(std::string("shader compilation failed: ") + log);
  }
  return s;
}

GLuint program(const char* vs, const char* fs, bool lit) {
  GLuint p = glCreateProgram();
  GLuint a = compile(GL_VERTEX_SHADER, vs);
  GLuint b = compile(GL_FRAGMENT_SHADER, fs);
  glAttachShader(p, a);
  glAttachShader(p, b);
  GLuint c = 0;
  if (lit) {
    c = compile(GL_FRAGMENT_SHADER, std::string("#version 330 core\n") + kLighting);
    glAttachShader(p, c);
  }
  glLinkProgram(p);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw RenderError(std::string("shader link failed: ") + log);
  }
  glDeleteShader(a);
  glDeleteShader(b);
  if (c) glDeleteShader(c);
  return p;
}

struct Mesh {
  GLuint vao = 0, vbo = 0;
  GLsizei count = 0;
  GLenum mode = GL_TRIANGLES;
};

// Interleaved position + normal.
Mesh upload(const std::vector<float>& pn, GLenum mode) {
  Mesh m;
  m.mode = mode;
  m.count = static_cast<GLsizei>(pn.size() / 6);
  glGenVertexArrays(1, &m.vao);
  glBindVertexArray(m.vao);
  glGenBuffers(1, &m.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(pn.size() * sizeof(float)), pn.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  return m;
}

// A framebuffer with a colour and a depth renderbuffer, `samples` per pixel (0: single-sample).
void create_target(int samples, int w, int h, GLuint& fbo, GLuint& colour_rb, GLuint& depth_rb) {
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glGenRenderbuffers(1, &colour_rb);
  glBindRenderbuffer(GL_RENDERBUFFER, colour_rb);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_rb);
  glGenRenderbuffers(1, &depth_rb);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) throw RenderError("framebuffer incomplete");
}

void push(std::vector<float>& v, glm::vec3 p, glm::vec3 n) {
  v.insert(v.end(), {p.x, p.y, p.z, n.x, n.y, n.z});
}

// Unit sphere, latitude-longitude triangles.
std::vector<float> sphere_mesh(int slices, int stacks) {
  std::vector<float> v;
  auto at = [&](int i, int j) {
    const double th = kPi * j / stacks, ph = 2 * kPi * i / slices;
    return glm::vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
  };
  for (int j = 0; j < stacks; ++j)
    for (int i = 0; i < slices; ++i) {
      glm::vec3 a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      for (auto p : {a, d, c, a, c, b}) push(v, p, p);
    }
  return v;
}

// Cylinder along x, radius r, from -h to h, with outward normals, plus both base discs.
std::vector<float> cylinder_mesh(float r, float h, int n) {
  std::vector<float> v;
  auto ring = [&](int i) {
    const double ph = 2 * kPi * i / n;
    return glm::vec2(static_cast<float>(std::cos(ph)), static_cast<float>(std::sin(ph)));
  };
  for (int i = 0; i < n; ++i) {
    glm::vec2 a = ring(i), b = ring(i + 1);
    glm::vec3 p0(-h, r * a.x, r * a.y), p1(h, r * a.x, r * a.y), p2(h, r * b.x, r * b.y), p3(-h, r * b.x, r * b.y);
    glm::vec3 na(0, a.x, a.y), nb(0, b.x, b.y);
    push(v, p0, na), push(v, p2, nb), push(v, p1, na);  // counter-clockwise seen from outside
    push(v, p0, na), push(v, p3, nb), push(v, p2, nb);
    // bases: +x disc faces +x, -x disc faces -x (counter-clockwise seen from outside)
    push(v, {h, 0, 0}, {1, 0, 0}), push(v, {h, r * a.x, r * a.y}, {1, 0, 0}), push(v, {h, r * b.x, r * b.y}, {1, 0, 0});
    push(v, {-h, 0, 0}, {-1, 0, 0}), push(v, {-h, r * b.x, r * b.y}, {-1, 0, 0}), push(v, {-h, r * a.x, r * a.y}, {-1, 0, 0});
  }
  return v;
}

std::vector<float> rings_mesh(float r, float h, int n) {
  std::vector<float> v;
  for (float x : {-h, h})
    for (int i = 0; i < n; ++i)
      for (int k : {i, i + 1}) {
        const double ph = 2 * kPi * k / n;
        push(v, {x, r * static_cast<float>(std::cos(ph)), r * static_cast<float>(std::sin(ph))}, {0, 0, 0});
      }
  return v;
}


}  // namespace

void camera_matrices(const RenderSettings& s_, float R, float vial_length_m, float view_out[16], float proj_out[16]) {
  const float Hh = 0.5f * vial_length_m;
  const int W = s_.width_px, H = s_.height_px;
  // Camera: fixed direction per preset, distance that fits the vial (plus 15 % margin) in a 30 degree
  // vertical field of view.
  glm::vec3 dir, up(0, 0, 1);
  switch (s_.camera) {
    case CameraPreset::Side: dir = glm::vec3(0, -1, 0); break;
    case CameraPreset::Oblique: dir = glm::normalize(glm::vec3(0.55f, -1.0f, 0.6f)); break;
    case CameraPreset::Axial: dir = glm::vec3(1, 0, 0); break;
  }
  const float aspect = static_cast<float>(W) / static_cast<float>(H);
  const float vfov = glm::radians(30.0f);
  const float bound = std::sqrt(Hh * Hh + R * R);  // radius of the vial's bounding sphere [m]
  const float half_w = s_.camera == CameraPreset::Axial ? R : (s_.camera == CameraPreset::Side ? Hh : bound);
  const float half_h = s_.camera == CameraPreset::Oblique ? bound : R;
  const float th = std::tan(0.5f * vfov);
  const float dist = 1.15f * std::max(half_w / (th * aspect), half_h / th) + (s_.camera == CameraPreset::Axial ? Hh : R);
  const glm::vec3 eye = dir * dist;
  const glm::mat4 view = glm::lookAt(eye, glm::vec3(0), up);
  const float near_m = std::max(1e-4f, dist - 1.2f * bound), far_m = dist + 1.2f * bound;
  const glm::mat4 proj = glm::perspective(vfov, aspect, near_m, far_m);
  std::memcpy(view_out, glm::value_ptr(view), 16 * sizeof(float));
  std::memcpy(proj_out, glm::value_ptr(proj), 16 * sizeof(float));

}

float axis_px_per_m(const RenderSettings& s, float vial_radius_m, float vial_length_m) {
  float v[16], p[16];
  camera_matrices(s, vial_radius_m, vial_length_m, v, p);
  const glm::mat4 view = glm::make_mat4(v), proj = glm::make_mat4(p);
  const glm::vec3 right(view[0][0], view[1][0], view[2][0]);  // the camera's x axis in vial coordinates
  const glm::vec4 a = proj * view * glm::vec4(0, 0, 0, 1), b = proj * view * glm::vec4(1e-2f * right, 1);
  const float dx = 0.5f * s.width_px * (b.x / b.w - a.x / a.w), dy = 0.5f * s.height_px * (b.y / b.w - a.y / a.w);
  return std::sqrt(dx * dx + dy * dy) / 1e-2f;  // [px per m] for a 1 cm segment through the centre
}

struct Renderer::Gl {
  GLuint fbo = 0, colour_rb = 0, depth_rb = 0;         // drawing target (multisampled when msaa > 0)
  GLuint resolve_fbo = 0, resolve_rb = 0;              // single-sample target when msaa > 0
  GLuint bg_fbo = 0, bg_colour_rb = 0, bg_depth_rb = 0;  // the static back half of the vial, drawn once
  bool bg_valid = false;
  GLuint sphere_prog = 0, mesh_prog = 0;
  GLuint cmap_tex = 0;
  GLuint quad_vbo = 0, inst_vbo = 0, scalar_vbo = 0, sphere_vao = 0;
  Mesh ball, vial, rings;
  float vial_r = -1, vial_h = -1;
  std::vector<std::uint8_t> rows;  // read-back buffer, bottom row first

  // Set-up, in the order the constructor calls them.
  void create_targets(const RenderSettings& s);
  void create_colour_map();
  void create_sphere_vao();
  // Per frame, in the order render_into() calls them.
  void rebuild_vial(float R, float Hh);
  void mesh_uniforms(const glm::mat4& model, const glm::mat4& view, const glm::mat4& proj, glm::vec4 base, float spec,
                     float flip);
  void draw_background(const RenderSettings& s, const glm::mat4& view, const glm::mat4& proj);
  void draw_ball(const FrameData& f, const glm::mat4& view, const glm::mat4& proj);
  void draw_powder(const FrameData& f, std::size_t n, const glm::mat4& view, const glm::mat4& proj);
  void draw_outlines(const RenderSettings& s, const glm::mat4& view, const glm::mat4& proj);
  void read_back(const RenderSettings& s, std::vector<std::uint8_t>& out);
};

void Renderer::Gl::create_targets(const RenderSettings& s) {
  create_target(s.msaa_samples, s.width_px, s.height_px, fbo, colour_rb, depth_rb);
  create_target(s.msaa_samples, s.width_px, s.height_px, bg_fbo, bg_colour_rb, bg_depth_rb);
  if (s.msaa_samples > 0) {
    glGenFramebuffers(1, &resolve_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
    glGenRenderbuffers(1, &resolve_rb);
    glBindRenderbuffer(GL_RENDERBUFFER, resolve_rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, s.width_px, s.height_px);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) throw RenderError("resolve framebuffer incomplete");
  }
}

void Renderer::Gl::create_colour_map() {
  std::vector<std::uint8_t> texels;
  for (auto c : conversion_colour_stops()) texels.insert(texels.end(), {c.r, c.g, c.b, 255});
  glGenTextures(1, &cmap_tex);
  glBindTexture(GL_TEXTURE_2D, cmap_tex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 11, 1, 0, GL_RGBA, GL_UNSIGNED_BYTE, texels.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

void Renderer::Gl::create_sphere_vao() {
  const float corners[] = {-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1};
  glGenVertexArrays(1, &sphere_vao);
  glBindVertexArray(sphere_vao);
  glGenBuffers(1, &quad_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, quad_vbo);
  glBufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  glGenBuffers(1, &inst_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, inst_vbo);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glVertexAttribDivisor(1, 1);
  glGenBuffers(1, &scalar_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, scalar_vbo);
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
  glVertexAttribDivisor(2, 1);
  glBindVertexArray(0);
}

Renderer::Renderer(GlContext& ctx, const RenderSettings& s) : ctx_(ctx), s_(s), gl_(std::make_unique<Gl>()) {
  if (s.width_px < 16 || s.height_px < 16 || s.width_px > 8192 || s.height_px > 8192)
    throw RenderError("image size " + std::to_string(s.width_px) + "x" + std::to_string(s.height_px) +
                      " is out of range; accepted: 16..8192 pixels each way");
  ctx_.make_current();
  auto& g = *gl_;
  GLint max_samples = 0;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  if (s.msaa_samples < 0 || s.msaa_samples > max_samples)
    throw RenderError("msaa_samples " + std::to_string(s.msaa_samples) + " is out of range; accepted: 0.." +
                      std::to_string(max_samples) + " on this renderer");
  g.create_targets(s);

  g.sphere_prog = program(kSphereVs, kSphereFs, true);
  g.mesh_prog = program(kMeshVs, kMeshFs, true);

  // colour map: 11 texels, linear filtering reproduces the linear interpolation of conversion_colour()
  g.create_colour_map();

  // sphere impostors: one quad, instanced centres and scalars
  g.create_sphere_vao();

  g.ball = upload(sphere_mesh(48, 24), GL_TRIANGLES);

  if (glGetError() != GL_NO_ERROR) throw RenderError("OpenGL error while creating the renderer");
}

Renderer::~Renderer() {
  ctx_.make_current();
  auto& g = *gl_;
  glDeleteFramebuffers(1, &g.fbo);
  glDeleteFramebuffers(1, &g.bg_fbo);
  if (g.resolve_fbo) glDeleteFramebuffers(1, &g.resolve_fbo);
  GLuint rbs[] = {g.colour_rb, g.depth_rb, g.resolve_rb, g.bg_colour_rb, g.bg_depth_rb};
  glDeleteRenderbuffers(5, rbs);
  glDeleteProgram(g.sphere_prog);
  glDeleteProgram(g.mesh_prog);
  glDeleteTextures(1, &g.cmap_tex);
  GLuint bufs[] = {g.quad_vbo, g.inst_vbo, g.scalar_vbo, g.ball.vbo, g.vial.vbo, g.rings.vbo};
  glDeleteBuffers(6, bufs);
  GLuint vaos[] = {g.sphere_vao, g.ball.vao, g.vial.vao, g.rings.vao};
  glDeleteVertexArrays(4, vaos);
}

std::vector<std::uint8_t> Renderer::render(const FrameData& f) {
  std::vector<std::uint8_t> out;
  render_into(f, out);
  return out;
}

void Renderer::Gl::rebuild_vial(float R, float Hh) {
  if (vial.vao) {
    glDeleteBuffers(1, &vial.vbo), glDeleteVertexArrays(1, &vial.vao);
    glDeleteBuffers(1, &rings.vbo), glDeleteVertexArrays(1, &rings.vao);
  }
  vial = upload(cylinder_mesh(R, Hh, 128), GL_TRIANGLES);
  rings = upload(rings_mesh(R, Hh, 128), GL_LINES);
  vial_r = R, vial_h = Hh;
  bg_valid = false;
}

void Renderer::Gl::mesh_uniforms(const glm::mat4& model, const glm::mat4& view, const glm::mat4& proj, glm::vec4 base,
                                 float spec, float flip) {
  glUniformMatrix4fv(glGetUniformLocation(mesh_prog, "model"), 1, GL_FALSE, glm::value_ptr(model));
  glUniformMatrix4fv(glGetUniformLocation(mesh_prog, "view"), 1, GL_FALSE, glm::value_ptr(view));
  glUniformMatrix4fv(glGetUniformLocation(mesh_prog, "proj"), 1, GL_FALSE, glm::value_ptr(proj));
  glUniform4fv(glGetUniformLocation(mesh_prog, "base"), 1, glm::value_ptr(base));
  glUniform1f(glGetUniformLocation(mesh_prog, "spec"), spec);
  glUniform1f(glGetUniformLocation(mesh_prog, "flip"), flip);
}

void Renderer::Gl::draw_background(const RenderSettings& s, const glm::mat4& view, const glm::mat4& proj) {
  const int W = s.width_px, H = s.height_px;
  if (!bg_valid) {
    glBindFramebuffer(GL_FRAMEBUFFER, bg_fbo);
    glClearColor(0.11f, 0.12f, 0.14f, 1.0f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glUseProgram(mesh_prog);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_FRONT);
    mesh_uniforms(glm::mat4(1), view, proj, {0.42f, 0.44f, 0.48f, 1.0f}, 0.0f, -1.0f);
    glBindVertexArray(vial.vao);
    if (s.draw_vial) glDrawArrays(GL_TRIANGLES, 0, vial.count);
    glDisable(GL_CULL_FACE);
    bg_valid = true;
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, bg_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
  glBlitFramebuffer(0, 0, W, H, 0, 0, W, H, GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glUseProgram(mesh_prog);
}

void Renderer::Gl::draw_ball(const FrameData& f, const glm::mat4& view, const glm::mat4& proj) {
  glm::mat4 model = glm::translate(glm::mat4(1), glm::vec3(f.ball_centre[0], f.ball_centre[1], f.ball_centre[2]));
  model = glm::scale(model, glm::vec3(f.ball_radius_m));
  mesh_uniforms(model, view, proj, {0.72f, 0.74f, 0.78f, 1.0f}, 0.6f, 1.0f);
  glBindVertexArray(ball.vao);
  if (f.ball_radius_m > 0) glDrawArrays(GL_TRIANGLES, 0, ball.count);
}

void Renderer::Gl::draw_powder(const FrameData& f, std::size_t n, const glm::mat4& view, const glm::mat4& proj) {
  glBindBuffer(GL_ARRAY_BUFFER, inst_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(f.centres.size() * sizeof(float)), f.centres.data(), GL_STREAM_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, scalar_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * sizeof(float)), f.scalar.data(), GL_STREAM_DRAW);
  glUseProgram(sphere_prog);
  glUniformMatrix4fv(glGetUniformLocation(sphere_prog, "view"), 1, GL_FALSE, glm::value_ptr(view));
  glUniformMatrix4fv(glGetUniformLocation(sphere_prog, "proj"), 1, GL_FALSE, glm::value_ptr(proj));
  glUniform1f(glGetUniformLocation(sphere_prog, "radius"), f.particle_radius_m);
  glUniform1i(glGetUniformLocation(sphere_prog, "cmap"), 0);
  glBindVertexArray(sphere_vao);
  glDrawArraysInstanced(GL_TRIANGLES, 0, 6, static_cast<GLsizei>(n));
}

void Renderer::Gl::draw_outlines(const RenderSettings& s, const glm::mat4& view, const glm::mat4& proj) {
  glEnable(GL_BLEND);
  // colour blended, alpha kept opaque (the frame stays opaque where a translucent outline is drawn)
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  glUseProgram(mesh_prog);
  glDisable(GL_DEPTH_TEST);
  mesh_uniforms(glm::mat4(1), view, proj, {0.85f, 0.88f, 0.92f, 0.55f}, 0.0f, 0.0f);
  glBindVertexArray(rings.vao);
  if (s.draw_vial) glDrawArrays(GL_LINES, 0, rings.count);
}

void Renderer::Gl::read_back(const RenderSettings& s, std::vector<std::uint8_t>& out) {
  const int W = s.width_px, H = s.height_px;
  GLuint read_fbo = fbo;
  if (s.msaa_samples > 0) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo);
    glBlitFramebuffer(0, 0, W, H, 0, 0, W, H, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    read_fbo = resolve_fbo;
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, read_fbo);
  rows.resize(static_cast<std::size_t>(W) * H * 4);
  out.resize(rows.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
  if (glGetError() != GL_NO_ERROR) throw RenderError("OpenGL error while rendering a frame");
  const std::size_t stride = static_cast<std::size_t>(W) * 4;
  for (int y = 0; y < H; ++y) std::memcpy(&out[y * stride], &rows[(H - 1 - y) * stride], stride);
}

void Renderer::render_into(const FrameData& f, std::vector<std::uint8_t>& out) {
  ctx_.make_current();
  auto& g = *gl_;
  const int W = s_.width_px, H = s_.height_px;
  const std::size_t n = f.scalar.size();
  if (f.centres.size() != 3 * n) throw RenderError("frame data: centres and scalar sizes disagree");
  const float R = f.vial_radius_m, Hh = 0.5f * f.vial_length_m;
  if (g.vial_r != R || g.vial_h != Hh) g.rebuild_vial(R, Hh);

  float view_m[16], proj_m[16];
  camera_matrices(s_, R, f.vial_length_m, view_m, proj_m);
  const glm::mat4 view = glm::make_mat4(view_m), proj = glm::make_mat4(proj_m);
  glViewport(0, 0, W, H);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  if (s_.msaa_samples > 0) glEnable(GL_MULTISAMPLE);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, g.cmap_tex);

  // 1. background: the back half of the vial (its inside, opaque), static in the vial frame, so it is
  // drawn once and copied (colour and depth) into every frame; the front half is cut away.
  g.draw_background(s_, view, proj);

  // 2. ball (none when its radius is 0)
  g.draw_ball(f, view, proj);

  // 3. powder
  if (n > 0) g.draw_powder(f, n, view, proj);

  // 4. outlines of both bases on top
  g.draw_outlines(s_, view, proj);

  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glEnable(GL_DEPTH_TEST);
  glBindVertexArray(0);
  g.read_back(s_, out);

  // 5. overlay: colour bar, time and swing phase, scale bar (cairo and Pango, on the CPU)
  if (s_.overlay)
    draw_overlay(out, W, H, {f.t_s, f.period_s, axis_px_per_m(s_, R, f.vial_length_m), s_.overlay_text_scale, s_.overlay_time});
}

}  // namespace millviz
