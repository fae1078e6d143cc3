#pragma once
// The calibration chessboard of paper 002, Section VI.A(1): 10 mm x 17 mm, 1 mm squares, printed
// on a thin plate. Frame: origin at a board corner, +X along the 17 mm side, +Y along the 10 mm
// side, the printed face in z = 0 facing +Z, the plate below it. The square at the origin is black.
// Inner corners: a 16 x 9 grid (OpenCV pattern size (16, 9)) starting at (1, 1, 0).
#include "render/model.h"

namespace loupe::models {

struct ChessboardDims {
  int squares_x = 17;
  int squares_y = 10;
  double square = 1.0;
  double thickness = 0.5;  // chosen
};

Model make_chessboard(const ChessboardDims& dims = {});

}  // namespace loupe::models
