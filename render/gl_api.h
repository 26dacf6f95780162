// The OpenGL entry points millviz's renderer uses, called through a table of function pointers that the
// back end of the current context filled (OSMesaGetProcAddress or eglGetProcAddress), so that one binary
// drives either back end and needs neither library at link time (render/gl_context.cpp opens the one
// asked for with dlopen). Include this instead of <GL/gl.h>; every glXxx call after it goes through the
// table of the context current on the calling thread (GlContext::make_current sets it).
#pragma once

#define GL_GLEXT_PROTOTYPES 1  // the prototypes give the pointer types (decltype); nothing links to them
#include <GL/gl.h>
#include <GL/glext.h>

// Add a function here (and use it) to make it available to the renderer.
#define MILLVIZ_GL_FUNCTIONS(X) \
  X(glActiveTexture) \
  X(glAttachShader) \
  X(glBindBuffer) \
  X(glBindFramebuffer) \
  X(glBindRenderbuffer) \
  X(glBindTexture) \
  X(glBindVertexArray) \
  X(glBlendFunc) \
  X(glBlendFuncSeparate) \
  X(glBlitFramebuffer) \
  X(glBufferData) \
  X(glCheckFramebufferStatus) \
  X(glClear) \
  X(glClearColor) \
  X(glClearDepth) \
  X(glCompileShader) \
  X(glCreateProgram) \
  X(glCreateShader) \
  X(glCullFace) \
  X(glDeleteBuffers) \
  X(glDeleteFramebuffers) \
  X(glDeleteProgram) \
  X(glDeleteRenderbuffers) \
  X(glDeleteShader) \
  X(glDeleteTextures) \
  X(glDeleteVertexArrays) \
  X(glDepthFunc) \
  X(glDepthMask) \
  X(glDisable) \
  X(glDrawArrays) \
  X(glDrawArraysInstanced) \
  X(glEnable) \
  X(glEnableVertexAttribArray) \
  X(glFramebufferRenderbuffer) \
  X(glGenBuffers) \
  X(glGenFramebuffers) \
  X(glGenRenderbuffers) \
  X(glGenTextures) \
  X(glGenVertexArrays) \
  X(glGetError) \
  X(glGetIntegerv) \
  X(glGetProgramInfoLog) \
  X(glGetProgramiv) \
  X(glGetShaderInfoLog) \
  X(glGetShaderiv) \
  X(glGetString) \
  X(glGetUniformLocation) \
  X(glLinkProgram) \
  X(glPixelStorei) \
  X(glReadPixels) \
  X(glRenderbufferStorage) \
  X(glRenderbufferStorageMultisample) \
  X(glShaderSource) \
  X(glTexImage2D) \
  X(glTexParameteri) \
  X(glUniform1f) \
  X(glUniform1i) \
  X(glUniform2f) \
  X(glUniform4fv) \
  X(glUniformMatrix4fv) \
  X(glUseProgram) \
  X(glVertexAttribDivisor) \
  X(glVertexAttribPointer) \
  X(glViewport)

namespace millviz::glapi {

struct Table {
#define MILLVIZ_GL_MEMBER(name) decltype(&::name) name = nullptr;
  MILLVIZ_GL_FUNCTIONS(MILLVIZ_GL_MEMBER)
#undef MILLVIZ_GL_MEMBER
};

// The table of the context current on this thread; throws RenderError when no millviz context is current.
const Table& current();
// Set by GlContext::make_current (null: none).
void set_current(const Table* t);

}  // namespace millviz::glapi

#ifndef MILLVIZ_GL_NO_REDIRECT
#define glActiveTexture ::millviz::glapi::current().glActiveTexture
#define glAttachShader ::millviz::glapi::current().glAttachShader
#define glBindBuffer ::millviz::glapi::current().glBindBuffer
#define glBindFramebuffer ::millviz::glapi::current().glBindFramebuffer
#define glBindRenderbuffer ::millviz::glapi::current().glBindRenderbuffer
#define glBindTexture ::millviz::glapi::current().glBindTexture
#define glBindVertexArray ::millviz::glapi::current().glBindVertexArray
#define glBlendFunc ::millviz::glapi::current().glBlendFunc
#define glBlendFuncSeparate ::millviz::glapi::current().glBlendFuncSeparate
#define glBlitFramebuffer ::millviz::glapi::current().glBlitFramebuffer
#define glBufferData ::millviz::glapi::current().glBufferData
#define glCheckFramebufferStatus ::millviz::glapi::current().glCheckFramebufferStatus
#define glClear ::millviz::glapi::current().glClear
#define glClearColor ::millviz::glapi::current().glClearColor
#define glClearDepth ::millviz::glapi::current().glClearDepth
#define glCompileShader ::millviz::glapi::current().glCompileShader
#define glCreateProgram ::millviz::glapi::current().glCreateProgram
#define glCreateShader ::millviz::glapi::current().glCreateShader
#define glCullFace ::millviz::glapi::current().glCullFace
#define glDeleteBuffers ::millviz::glapi::current().glDeleteBuffers
#define glDeleteFramebuffers ::millviz::glapi::current().glDeleteFramebuffers
#define glDeleteProgram ::millviz::glapi::current().glDeleteProgram
#define glDeleteRenderbuffers ::millviz::glapi::current().glDeleteRenderbuffers
#define glDeleteShader ::millviz::glapi::current().glDeleteShader
#define glDeleteTextures ::millviz::glapi::current().glDeleteTextures
#define glDeleteVertexArrays ::millviz::glapi::current().glDeleteVertexArrays
#define glDepthFunc ::millviz::glapi::current().glDepthFunc
#define glDepthMask ::millviz::glapi::current().glDepthMask
#define glDisable ::millviz::glapi::current().glDisable
#define glDrawArrays ::millviz::glapi::current().glDrawArrays
#define glDrawArraysInstanced ::millviz::glapi::current().glDrawArraysInstanced
#define glEnable ::millviz::glapi::current().glEnable
#define glEnableVertexAttribArray ::millviz::glapi::current().glEnableVertexAttribArray
#define glFramebufferRenderbuffer ::millviz::glapi::current().glFramebufferRenderbuffer
#define glGenBuffers ::millviz::glapi::current().glGenBuffers
#define glGenFramebuffers ::millviz::glapi::current().glGenFramebuffers
#define glGenRenderbuffers ::millviz::glapi::current().glGenRenderbuffers
#define glGenTextures ::millviz::glapi::current().glGenTextures
#define glGenVertexArrays ::millviz::glapi::current().glGenVertexArrays
#define glGetError ::millviz::glapi::current().glGetError
#define glGetIntegerv ::millviz::glapi::current().glGetIntegerv
#define glGetProgramInfoLog ::millviz::glapi::current().glGetProgramInfoLog
#define glGetProgramiv ::millviz::glapi::current().glGetProgramiv
#define glGetShaderInfoLog ::millviz::glapi::current().glGetShaderInfoLog
#define glGetShaderiv ::millviz::glapi::current().glGetShaderiv
#define glGetString ::millviz::glapi::current().glGetString
#define glGetUniformLocation ::millviz::glapi::current().glGetUniformLocation
#define glLinkProgram ::millviz::glapi::current().glLinkProgram
#define glPixelStorei ::millviz::glapi::current().glPixelStorei
#define glReadPixels ::millviz::glapi::current().glReadPixels
#define glRenderbufferStorage ::millviz::glapi::current().glRenderbufferStorage
#define glRenderbufferStorageMultisample ::millviz::glapi::current().glRenderbufferStorageMultisample
#define glShaderSource ::millviz::glapi::current().glShaderSource
#define glTexImage2D ::millviz::glapi::current().glTexImage2D
#define glTexParameteri ::millviz::glapi::current().glTexParameteri
#define glUniform1f ::millviz::glapi::current().glUniform1f
#define glUniform1i ::millviz::glapi::current().glUniform1i
#define glUniform2f ::millviz::glapi::current().glUniform2f
#define glUniform4fv ::millviz::glapi::current().glUniform4fv
#define glUniformMatrix4fv ::millviz::glapi::current().glUniformMatrix4fv
#define glUseProgram ::millviz::glapi::current().glUseProgram
#define glVertexAttribDivisor ::millviz::glapi::current().glVertexAttribDivisor
#define glVertexAttribPointer ::millviz::glapi::current().glVertexAttribPointer
#define glViewport ::millviz::glapi::current().glViewport
#endif
