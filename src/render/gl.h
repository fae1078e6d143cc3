#pragma once
// The one place that includes OpenGL. glvnd's libOpenGL exports every core entry point, so the
// prototypes are used directly (no loader needed on Debian 12).
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>

#include <string>

namespace loupe {

// Throws loupe::Error naming `what` if glGetError reports a problem. Called after each
// group of GL calls (cheap next to the draw calls themselves).
void gl_check(const char* what);

}  // namespace loupe
