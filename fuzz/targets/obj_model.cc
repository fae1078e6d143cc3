// A .obj model (assimp), as `loupe model info` or a scene's "path" hands it over.
#include "fuzz/fuzz_target.h"
#include "render/model_io.h"

LOUPE_FUZZ_TARGET(obj_model) {
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "input/model.obj");
  loupe::fuzz::read_or_refuse([&] { loupe::load_model(file); });
}
