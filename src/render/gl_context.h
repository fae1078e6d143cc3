#pragma once
// An OpenGL 4.5 core context the renderer draws with. Two implementations: EGL headless
// (egl_context.h) and a GLFW window (glfw_window.h). The renderer only needs make_current().
#include <string>

namespace loupe {

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual void make_current() = 0;
  // "EGL surfaceless: llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile) Mesa 22.3.6"
  virtual std::string description() const = 0;
};

// GL_RENDERER / GL_VERSION of the current context.
std::string current_gl_renderer();

}  // namespace loupe
