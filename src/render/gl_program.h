#pragma once
// A linked GLSL program built from shader files under shaders/ (see shader_source.h).
#include <string>
#include <unordered_map>

namespace loupe {

class GlProgram {
 public:
  // Compiles and links; throws loupe::Error with the shader name and the driver's log.
  GlProgram(const std::string& vertex_shader, const std::string& fragment_shader);
  ~GlProgram();
  GlProgram(const GlProgram&) = delete;
  GlProgram& operator=(const GlProgram&) = delete;

  unsigned int id() const { return program_; }
  // Location of a uniform (-1 if the driver optimised it away, which GL then ignores).
  int uniform(const std::string& name);

 private:
  unsigned int program_ = 0;
  std::unordered_map<std::string, int> locations_;
};

}  // namespace loupe
