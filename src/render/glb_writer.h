#pragma once
// Writing a loupe::Model as binary glTF 2.0 (.glb), the format the model generator produces and
// load_model() reads back exactly.
#include <filesystem>

#include "render/model.h"

namespace loupe {

// Writes `model` to `file` (coordinates in millimetres, as in the model): one node, mesh and
// material per part (POSITION with min/max, NORMAL, UNSIGNED_INT indices, baseColorFactor = the
// part colour, all named after the part) and one mesh-less node per datum, encoded as described
// at kDatumExtrasKey in render/model_io.h. The file is replaced atomically (temporary file in the
// same folder, then rename) and the bytes depend only on the model, so regenerating a file
// reproduces it exactly. Throws loupe::Error naming the file if the model is invalid (see
// Model::validate; a part without triangles is refused too) or the file cannot be written.
void save_glb(const Model& model, const std::filesystem::path& file);

}  // namespace loupe
