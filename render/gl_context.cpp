#include "gl_context.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <vector>

namespace millviz {

std::string GlContext::renderer() const {
  const auto* s = glGetString(GL_RENDERER);
  return s ? reinterpret_cast<const char*>(s) : "unknown";
}
std::string GlContext::version() const {
  const auto* s = glGetString(GL_VERSION);
  return s ? reinterpret_cast<const char*>(s) : "unknown";
}

namespace {

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext() : buffer_(16 * 16 * 4) {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx_) throw RenderError("OSMesa could not create an OpenGL 3.3 core context (libosmesa6 with llvmpipe is needed)");
    make_current();
  }
  ~OsMesaContext() override { OSMesaDestroyContext(ctx_); }
  void make_current() override {
    if (!OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, 16, 16))
      throw RenderError("OSMesaMakeCurrent failed");
  }

 private:
  OSMesaContext ctx_ = nullptr;
  std::vector<unsigned char> buffer_;
};

}  // namespace

std::unique_ptr<GlContext> create_osmesa_context() { return std::make_unique<OsMesaContext>(); }

}  // namespace millviz
