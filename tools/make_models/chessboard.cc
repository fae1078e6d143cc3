#include "chessboard.h"

#include "mesh_builder.h"

namespace loupe::models {

Model make_chessboard(const ChessboardDims& d) {
  // One thin closed box per square; neighbours share coincident (hidden) side faces.
  Mesh black, white;
  for (int j = 0; j < d.squares_y; ++j) {
    for (int i = 0; i < d.squares_x; ++i) {
      Mesh& m = (i + j) % 2 == 0 ? black : white;
      add_box(m, {i * d.square, j * d.square, -d.thickness},
              {(i + 1) * d.square, (j + 1) * d.square, 0.0});
    }
  }
  Model model;
  model.name = "chessboard";
  model.parts.push_back(to_part("black", black, {0.03f, 0.03f, 0.03f}));
  model.parts.push_back(to_part("white", white, {0.92f, 0.92f, 0.92f}));
  model.datums.push_back({"origin", Datum::Kind::kPoint, {0, 0, 0}, {0, 0, 0}});
  model.datums.push_back(
      {"inner_corner_origin", Datum::Kind::kPoint, {d.square, d.square, 0}, {0, 0, 0}});
  model.datums.push_back({"grid_x", Datum::Kind::kAxis, {d.square, d.square, 0}, {1, 0, 0}});
  model.datums.push_back({"grid_y", Datum::Kind::kAxis, {d.square, d.square, 0}, {0, 1, 0}});
  return model;
}

}  // namespace loupe::models
