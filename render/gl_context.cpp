#include "gl_context.h"

#include <dlfcn.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <vector>

#define MILLVIZ_GL_NO_REDIRECT  // here the table is filled, so the gl* names stay the table's members
#include "gl_api.h"

// Types and constants only: the functions are looked up in the library opened at run time.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>

namespace millviz {

namespace glapi {
namespace {
thread_local const Table* g_current = nullptr;
}
const Table& current() {
  if (!g_current) throw RenderError("OpenGL call without a current millviz context");
  return *g_current;
}
void set_current(const Table* t) { g_current = t; }
}  // namespace glapi

GlBackend gl_backend_from_name(const std::string& name) {
  if (name == "auto") return GlBackend::Auto;
  if (name == "osmesa") return GlBackend::OsMesa;
  if (name == "egl") return GlBackend::Egl;
  throw RenderError("GL back end '" + name + "' is unknown; accepted: auto, osmesa, egl");
}

const char* gl_backend_name(GlBackend b) {
  switch (b) {
    case GlBackend::Auto: return "auto";
    case GlBackend::OsMesa: return "osmesa";
    case GlBackend::Egl: return "egl";
  }
  return "?";
}

std::string GlContext::renderer() const {
  const auto* s = glapi::current().glGetString(GL_RENDERER);
  return s ? reinterpret_cast<const char*>(s) : "unknown";
}
std::string GlContext::version() const {
  const auto* s = glapi::current().glGetString(GL_VERSION);
  return s ? reinterpret_cast<const char*>(s) : "unknown";
}

namespace {

std::atomic<GlBackend> g_default{GlBackend::Auto};

// dlopen of the first library name that loads; RTLD_LOCAL, so that its gl* symbols do not interpose.
void* open_library(std::initializer_list<const char*> names, std::string& why) {
  for (const char* n : names) {
    if (void* h = dlopen(n, RTLD_NOW | RTLD_LOCAL)) return h;
    const char* e = dlerror();
    why += std::string(why.empty() ? "" : "; ") + (e ? e : n);
  }
  return nullptr;
}

template <class F>
F symbol(void* lib, const char* name, const char* library) {
  void* p = dlsym(lib, name);
  if (!p) throw RenderError(std::string(library) + " has no " + name);
  return reinterpret_cast<F>(p);
}

// Fills the table through `get` (a GetProcAddress); throws naming the first function it lacks.
template <class Get>
glapi::Table load_table(Get get, const char* backend) {
  glapi::Table t;
#define MILLVIZ_GL_LOAD(name)                                                                          \
  t.name = reinterpret_cast<decltype(t.name)>(get(#name));                                             \
  if (!t.name) throw RenderError(std::string(backend) + ": no OpenGL entry point " #name);
  MILLVIZ_GL_FUNCTIONS(MILLVIZ_GL_LOAD)
#undef MILLVIZ_GL_LOAD
  return t;
}

// ---- OSMesa ----

struct OsMesaLib {
  void* handle = nullptr;
  decltype(&::OSMesaCreateContextAttribs) create = nullptr;
  decltype(&::OSMesaMakeCurrent) make_current = nullptr;
  decltype(&::OSMesaDestroyContext) destroy = nullptr;
  glapi::Table gl;
};

const OsMesaLib& osmesa() {  // opened once per process
  static std::once_flag once;
  static OsMesaLib lib;
  static std::string error;
  std::call_once(once, [] {
    try {
      std::string why;
      lib.handle = open_library({"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"}, why);
      if (!lib.handle) throw RenderError("cannot load libOSMesa (" + why + ")");
      lib.create = symbol<decltype(lib.create)>(lib.handle, "OSMesaCreateContextAttribs", "libOSMesa");
      lib.make_current = symbol<decltype(lib.make_current)>(lib.handle, "OSMesaMakeCurrent", "libOSMesa");
      lib.destroy = symbol<decltype(lib.destroy)>(lib.handle, "OSMesaDestroyContext", "libOSMesa");
      auto get = symbol<decltype(&::OSMesaGetProcAddress)>(lib.handle, "OSMesaGetProcAddress", "libOSMesa");
      lib.gl = load_table([&](const char* n) { return reinterpret_cast<void*>(get(n)); }, "OSMesa");
    } catch (const RenderError& e) {
      error = e.what();
    }
  });
  if (!error.empty()) throw RenderError(error);
  return lib;
}

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext() : lib_(osmesa()), buffer_(16 * 16 * 4) {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    ctx_ = lib_.create(attribs, nullptr);
    if (!ctx_) throw RenderError("OSMesa could not create an OpenGL 3.3 core context (libosmesa6 with llvmpipe is needed)");
    make_current();
  }
  ~OsMesaContext() override {
    if (glapi_is_mine()) glapi::set_current(nullptr);
    lib_.destroy(ctx_);
  }
  void make_current() override {
    if (!lib_.make_current(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, 16, 16)) throw RenderError("OSMesaMakeCurrent failed");
    glapi::set_current(&lib_.gl);
  }
  GlBackend backend() const override { return GlBackend::OsMesa; }

 private:
  bool glapi_is_mine() const {
    try {
      return &glapi::current() == &lib_.gl;
    } catch (const RenderError&) {
      return false;
    }
  }
  const OsMesaLib& lib_;
  OSMesaContext ctx_ = nullptr;
  std::vector<unsigned char> buffer_;
};

// ---- EGL, surfaceless platform ----

struct EglLib {
  void* handle = nullptr;
  PFNEGLGETPROCADDRESSPROC get_proc = nullptr;
  decltype(&::eglInitialize) initialize = nullptr;
  decltype(&::eglTerminate) terminate = nullptr;
  decltype(&::eglBindAPI) bind_api = nullptr;
  decltype(&::eglChooseConfig) choose_config = nullptr;
  decltype(&::eglCreateContext) create_context = nullptr;
  decltype(&::eglDestroyContext) destroy_context = nullptr;
  decltype(&::eglMakeCurrent) make_current = nullptr;
  decltype(&::eglGetError) get_error = nullptr;
  decltype(&::eglQueryString) query_string = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display = nullptr;
  glapi::Table gl;
};

const EglLib& egl() {  // opened once per process
  static std::once_flag once;
  static EglLib lib;
  static std::string error;
  std::call_once(once, [] {
    try {
      std::string why;
      lib.handle = open_library({"libEGL.so.1", "libEGL.so"}, why);
      if (!lib.handle) throw RenderError("cannot load libEGL (" + why + ")");
      lib.get_proc = symbol<PFNEGLGETPROCADDRESSPROC>(lib.handle, "eglGetProcAddress", "libEGL");
      lib.initialize = symbol<decltype(lib.initialize)>(lib.handle, "eglInitialize", "libEGL");
      lib.terminate = symbol<decltype(lib.terminate)>(lib.handle, "eglTerminate", "libEGL");
      lib.bind_api = symbol<decltype(lib.bind_api)>(lib.handle, "eglBindAPI", "libEGL");
      lib.choose_config = symbol<decltype(lib.choose_config)>(lib.handle, "eglChooseConfig", "libEGL");
      lib.create_context = symbol<decltype(lib.create_context)>(lib.handle, "eglCreateContext", "libEGL");
      lib.destroy_context = symbol<decltype(lib.destroy_context)>(lib.handle, "eglDestroyContext", "libEGL");
      lib.make_current = symbol<decltype(lib.make_current)>(lib.handle, "eglMakeCurrent", "libEGL");
      lib.get_error = symbol<decltype(lib.get_error)>(lib.handle, "eglGetError", "libEGL");
      lib.query_string = symbol<decltype(lib.query_string)>(lib.handle, "eglQueryString", "libEGL");
      const char* client = lib.query_string(EGL_NO_DISPLAY, EGL_EXTENSIONS);
      const std::string ext = client ? client : "";
      if (ext.find("EGL_MESA_platform_surfaceless") == std::string::npos)
        throw RenderError("EGL has no surfaceless platform (EGL_MESA_platform_surfaceless; Mesa's libegl-mesa0 provides it)");
      lib.get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(lib.get_proc("eglGetPlatformDisplayEXT"));
      if (!lib.get_platform_display) throw RenderError("EGL has no eglGetPlatformDisplayEXT");
      // With EGL_KHR_get_all_proc_addresses (Mesa, glvnd) eglGetProcAddress also gives the core functions.
      lib.gl = load_table([&](const char* n) { return reinterpret_cast<void*>(lib.get_proc(n)); }, "EGL");
    } catch (const RenderError& e) {
      error = e.what();
    }
  });
  if (!error.empty()) throw RenderError(error);
  return lib;
}

std::string egl_error(const EglLib& lib, const char* what) {
  char b[32];
  std::snprintf(b, sizeof b, "0x%04X", static_cast<unsigned>(lib.get_error()));
  return std::string("EGL: ") + what + " failed (error " + b + ")";
}

class EglContext final : public GlContext {
 public:
  EglContext() : lib_(egl()) {
    dpy_ = lib_.get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (dpy_ == EGL_NO_DISPLAY) throw RenderError(egl_error(lib_, "eglGetPlatformDisplayEXT(surfaceless)"));
    EGLint major = 0, minor = 0;
    if (!lib_.initialize(dpy_, &major, &minor)) throw RenderError(egl_error(lib_, "eglInitialize"));
    const std::string ext = lib_.query_string(dpy_, EGL_EXTENSIONS) ? lib_.query_string(dpy_, EGL_EXTENSIONS) : "";
    if (ext.find("EGL_KHR_surfaceless_context") == std::string::npos)
      throw RenderError("EGL display has no EGL_KHR_surfaceless_context");
    if (!lib_.bind_api(EGL_OPENGL_API)) throw RenderError(egl_error(lib_, "eglBindAPI(OpenGL)"));
    const EGLint cfg_attribs[] = {EGL_SURFACE_TYPE, 0, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig cfg = nullptr;
    EGLint n = 0;
    if (!lib_.choose_config(dpy_, cfg_attribs, &cfg, 1, &n) || n < 1) throw RenderError(egl_error(lib_, "eglChooseConfig"));
    const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                  EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    ctx_ = lib_.create_context(dpy_, cfg, EGL_NO_CONTEXT, ctx_attribs);
    if (ctx_ == EGL_NO_CONTEXT) throw RenderError(egl_error(lib_, "eglCreateContext(OpenGL 3.3 core)"));
    make_current();
  }
  ~EglContext() override {
    lib_.make_current(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);  // this thread's
    glapi::set_current(nullptr);
    lib_.destroy_context(dpy_, ctx_);
    // the display stays initialised: it is shared by every context of the process (eglTerminate would end them all)
  }
  void make_current() override {
    if (!lib_.make_current(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_)) throw RenderError(egl_error(lib_, "eglMakeCurrent"));
    glapi::set_current(&lib_.gl);
  }
  GlBackend backend() const override { return GlBackend::Egl; }

 private:
  const EglLib& lib_;
  EGLDisplay dpy_ = EGL_NO_DISPLAY;
  EGLContext ctx_ = EGL_NO_CONTEXT;
};

}  // namespace

void set_default_gl_backend(GlBackend b) { g_default = b; }
GlBackend default_gl_backend() { return g_default; }

std::unique_ptr<GlContext> create_osmesa_context() { return std::make_unique<OsMesaContext>(); }
std::unique_ptr<GlContext> create_egl_context() { return std::make_unique<EglContext>(); }

std::unique_ptr<GlContext> create_gl_context(GlBackend b) {
  if (b == GlBackend::OsMesa) return create_osmesa_context();
  if (b == GlBackend::Egl) return create_egl_context();
  std::string why;
  try {
    return create_osmesa_context();
  } catch (const RenderError& e) {
    why = e.what();
  }
  try {
    return create_egl_context();
  } catch (const RenderError& e) {
    throw RenderError("no OpenGL back end: OSMesa: " + why + "; EGL: " + e.what());
  }
}

std::unique_ptr<GlContext> create_gl_context() { return create_gl_context(default_gl_backend()); }

}  // namespace millviz
