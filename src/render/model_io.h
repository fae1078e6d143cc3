#pragma once
// Loading models from files into loupe::Model (millimetres, model frame).
//
// .gltf/.glb are read with tinygltf, every other extension (STL, OBJ, PLY, 3MF, ...) with Assimp.
// Node transforms are applied, normals are taken from the file or computed, and datums are read
// from glTF node extras (see kDatumExtrasKey). Any problem with the file throws loupe::Error whose
// message starts with the file path and says what is wrong; a hostile file never crashes or hangs.
#include <filesystem>
#include <string>

#include "render/model.h"

namespace loupe {

// glTF encoding of a Datum, shared by the loader and save_glb(): a node without a mesh whose
// extras hold
//   {"loupe_datum": {"kind": "point"|"axis"|"segment", "point": [x,y,z], "other": [x,y,z]}}
// with point = the point, axis origin or segment start, other = the axis direction or segment
// end ("other" may be omitted for a point). The node's name is the datum name. Coordinates are in
// the frame of the node's parent (the node's own transform is ignored: writers set its
// translation to `point` only so that other viewers show it in the right place).
inline constexpr const char* kDatumExtrasKey = "loupe_datum";

struct ModelLoadOptions {
  // Coordinates in the file are multiplied by scale_to_mm * (millimetres per `units`).
  double scale_to_mm = 1.0;
  // Length unit of the file: "mm", "um", "cm", "m" or "in".
  std::string units = "mm";
  // Faces meeting at more than this angle keep a sharp edge when normals are computed (files
  // without normals only).
  double crease_angle_deg = 30;

  // Throws loupe::Error on an unknown unit, a non-positive or non-finite scale or crease angle.
  void check() const;
  // scale_to_mm times the factor of `units`.
  double factor_to_mm() const;
};

// Millimetres per unit; throws loupe::Error naming the unit if it is unknown.
double unit_to_mm(const std::string& units);

// Loads a model; its name is the file stem. The result has passed Model::validate() and holds at
// least one triangle.
Model load_model(const std::filesystem::path& file, const ModelLoadOptions& options = {});

}  // namespace loupe
