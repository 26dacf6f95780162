// Headless OpenGL 3.3 core context behind a small interface, with two back ends: OSMesa (Mesa's off-screen
// library, removed from Mesa in 25.1) and EGL on the surfaceless platform (EGL_MESA_platform_surfaceless:
// Mesa's llvmpipe here, a GPU's driver where one exists). Both libraries are opened at run time (dlopen),
// so a binary built here runs where either is missing. Drawing always goes into an FBO owned by the
// renderer; an OSMesa context's own buffer is a token 16x16 one, an EGL context has none.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

namespace millviz {

struct RenderError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// auto: OSMesa when it loads and gives a 3.3 core context, else EGL (so that today's images stay the
// bytes they were where OSMesa exists, and the renderer keeps working where it does not).
enum class GlBackend { Auto, OsMesa, Egl };
GlBackend gl_backend_from_name(const std::string& name);  // "auto", "osmesa", "egl"; throws RenderError
const char* gl_backend_name(GlBackend b);

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual void make_current() = 0;
  virtual GlBackend backend() const = 0;  // OsMesa or Egl
  std::string renderer() const;  // GL_RENDERER of the current context
  std::string version() const;   // GL_VERSION of the current context
};

// The back end that create_gl_context() uses when none is given (the CLI's --gl); initially Auto.
void set_default_gl_backend(GlBackend b);
GlBackend default_gl_backend();

// A context of back end `b` (Auto: see above), OpenGL 3.3 core profile or newer, current on return.
// Throws RenderError saying what failed (for Auto: why each back end failed).
std::unique_ptr<GlContext> create_gl_context(GlBackend b);
std::unique_ptr<GlContext> create_gl_context();  // default_gl_backend()
std::unique_ptr<GlContext> create_osmesa_context();
std::unique_ptr<GlContext> create_egl_context();

}  // namespace millviz
