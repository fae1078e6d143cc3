#include "render/shader_source.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace loupe {

std::string shader_source(const std::string& name) {
  if (const char* dir = std::getenv("LOUPE_SHADER_DIR"); dir != nullptr && *dir != '\0') {
    const std::string path = std::string(dir) + "/" + name;
    std::ifstream in(path);
    if (!in) throw Error("shader " + path + ": cannot open (LOUPE_SHADER_DIR is set)");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  const std::string_view text = embedded_shader(name);
  if (text.empty()) throw Error("shader '" + name + "' is not embedded in this build");
  return std::string(text);
}

}  // namespace loupe
