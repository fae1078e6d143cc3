// A glTF model (tinygltf): binary .glb when the bytes start with its magic, else .gltf text.
#include <cstring>

#include "fuzz/fuzz_target.h"
#include "render/model_io.h"

LOUPE_FUZZ_TARGET(gltf_model) {
  const bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size),
                                            binary ? "input/model.glb" : "input/model.gltf");
  loupe::fuzz::read_or_refuse([&] { loupe::load_model(file); });
}
