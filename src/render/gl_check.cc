#include "core/error.h"
#include "render/gl.h"
#include "render/gl_context.h"

namespace loupe {

void gl_check(const char* what) {
  const GLenum err = glGetError();
  if (err == GL_NO_ERROR) return;
  // Drain the queue so the next check reports only new errors.
  while (glGetError() != GL_NO_ERROR) {
  }
  const char* name = "unknown error";
  switch (err) {
    case GL_INVALID_ENUM: name = "GL_INVALID_ENUM"; break;
    case GL_INVALID_VALUE: name = "GL_INVALID_VALUE"; break;
    case GL_INVALID_OPERATION: name = "GL_INVALID_OPERATION"; break;
    case GL_INVALID_FRAMEBUFFER_OPERATION: name = "GL_INVALID_FRAMEBUFFER_OPERATION"; break;
    case GL_OUT_OF_MEMORY: name = "GL_OUT_OF_MEMORY"; break;
    default: break;
  }
  throw Error(std::string("OpenGL error in ") + what + ": " + name);
}

std::string current_gl_renderer() {
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return std::string(renderer ? renderer : "?") + ", OpenGL " + (version ? version : "?");
}

}  // namespace loupe
