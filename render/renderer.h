// Vial-frame renderer (docs/outputs.md "Video and stills"): powder particles as ray-cast sphere impostors coloured
// by conversion degree, the ball as a shaded mesh, the vial as a cut-away cylinder (back half opaque,
// front half removed, both bases outlined), a colour bar and an overlay with time and swing phase.
// Takes plain frame data; knows nothing of the simulation.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "gl_context.h"

namespace millviz {

// One frame of the vial-frame scene. Lengths in m, vial frame (x along the axis, bases at +-L/2).
struct FrameData {
  std::vector<float> centres;       // 3 per particle [m]
  std::vector<float> scalar;        // per particle, conversion degree in [0, 1]
  float particle_radius_m = 1.5e-4f;
  std::array<float, 3> ball_centre{};  // [m]
  float ball_radius_m = 6.2e-3f;
  float vial_radius_m = 0.019f, vial_length_m = 0.058f;
  double t_s = 0;                   // overlay: simulated time [s]
  double period_s = 0;              // overlay: swing period [s] (0: no phase shown)
};

enum class CameraPreset { Side, Oblique, Axial };
CameraPreset camera_preset_from_name(const std::string& name);  // "side", "oblique", "axial"

struct RenderSettings {
  int width_px = 1280, height_px = 720;
  int msaa_samples = 0;             // 0: off
  CameraPreset camera = CameraPreset::Side;
  bool overlay = true;              // colour bar, time and phase, scale bar (render/overlay.h)
  double overlay_text_scale = 1;    // the overlay's sizes against a 720-pixel-high frame's
  bool overlay_time = true;         // the overlay's time and phase line
  bool draw_vial = true;            // false: particles and ball only (analytic tests)
};

// View and projection (column-major 4x4, OpenGL conventions) that render() uses for these settings and
// this vial; a CPU reference can reproduce the rays from them.
void camera_matrices(const RenderSettings& s, float vial_radius_m, float vial_length_m, float view[16], float proj[16]);

// Image scale [px/m] in the plane through the vial's centre facing the camera (the overlay's scale bar).
float axis_px_per_m(const RenderSettings& s, float vial_radius_m, float vial_length_m);

class Renderer {
 public:
  // Needs a current context; creates the FBO and the GL programs. Throws RenderError.
  Renderer(GlContext& ctx, const RenderSettings& s);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  // RGBA8 pixels, rows top to bottom, width*height*4 bytes.
  std::vector<std::uint8_t> render(const FrameData& f);
  // The same into `out`, reusing its storage (no page faults per frame in a video loop).
  void render_into(const FrameData& f, std::vector<std::uint8_t>& out);
  const RenderSettings& settings() const { return s_; }

 private:
  struct Gl;
  GlContext& ctx_;
  RenderSettings s_;
  std::unique_ptr<Gl> gl_;
};

}  // namespace millviz
