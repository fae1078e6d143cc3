#pragma once
// GLSL sources. They live as files under shaders/ and are embedded into the binary at build time
// (cmake/embed_shaders.cmake); LOUPE_SHADER_DIR, when set, makes shader_source() read the files
// from that folder instead, so shaders can be edited without rebuilding.
#include <string>
#include <string_view>

namespace loupe {

// The embedded text of shaders/<name>, or empty if there is no such shader.
std::string_view embedded_shader(std::string_view name);

// The source of shaders/<name>; throws loupe::Error if it is not found.
std::string shader_source(const std::string& name);

}  // namespace loupe
