// Headless OpenGL 3.3 core context behind a small interface, so that another implementation (EGL
// surfaceless) can replace OSMesa, which Mesa dropped in 25.1. Drawing always goes into an FBO owned by
// the renderer; the context's own buffer is a token 16x16 one.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

namespace millviz {

struct RenderError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual void make_current() = 0;
  std::string renderer() const;  // GL_RENDERER of the current context
  std::string version() const;   // GL_VERSION of the current context
};

// OSMesa context, OpenGL 3.3 core profile or newer; made current on return. Throws RenderError.
std::unique_ptr<GlContext> create_osmesa_context();

}  // namespace millviz
