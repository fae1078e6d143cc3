// A scene file (`loupe render --scene`, a bench's "scene").
#include "fuzz/fuzz_target.h"
#include "render/scene.h"

LOUPE_FUZZ_TARGET(scene_json) {
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "scenes/input.json");
  loupe::fuzz::read_or_refuse([&] { loupe::load_scene(file); });
}
