#include "render/gl_program.h"

#include <vector>

#include "core/error.h"
#include "render/gl.h"
#include "render/shader_source.h"

namespace loupe {
namespace {

GLuint compile(GLenum stage, const std::string& name) {
  const std::string source = shader_source(name);
  GLuint shader = glCreateShader(stage);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(length) + 1, '\0');
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    glDeleteShader(shader);
    throw Error("shader " + name + " does not compile: " + log.data());
  }
  return shader;
}

}  // namespace

GlProgram::GlProgram(const std::string& vertex_shader, const std::string& fragment_shader) {
  const GLuint vs = compile(GL_VERTEX_SHADER, vertex_shader);
  GLuint fs = 0;
  try {
    fs = compile(GL_FRAGMENT_SHADER, fragment_shader);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  program_ = glCreateProgram();
  glAttachShader(program_, vs);
  glAttachShader(program_, fs);
  glLinkProgram(program_);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = GL_FALSE;
  glGetProgramiv(program_, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetProgramiv(program_, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(length) + 1, '\0');
    glGetProgramInfoLog(program_, length, nullptr, log.data());
    glDeleteProgram(program_);
    throw Error("program " + vertex_shader + " + " + fragment_shader + " does not link: " +
                log.data());
  }
}

GlProgram::~GlProgram() {
  if (program_ != 0) glDeleteProgram(program_);
}

int GlProgram::uniform(const std::string& name) {
  auto it = locations_.find(name);
  if (it != locations_.end()) return it->second;
  const int loc = glGetUniformLocation(program_, name.c_str());
  locations_[name] = loc;
  return loc;
}

}  // namespace loupe
