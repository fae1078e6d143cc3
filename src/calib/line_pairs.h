#pragma once
// The correspondences of the step-wise virtual calibration (paper 002, §III.B): pairs of a real
// image line segment (two endpoints, OpenCV pixels) and a model 3D segment (two points, mm, world
// frame), plus optional check points (a pixel and its 3D point) for the average point error of
// eq (19). The image endpoints need not correspond to the model endpoints: eq (9) measures the
// normal distance of each image endpoint from the projected (infinite) model line.
//
// File (--pairs FILE.json):
//   {"pairs": [{"image": [[u1,v1],[u2,v2]], "model": [[x1,y1,z1],[x2,y2,z2]]}, ...],
//    "check_points": [{"image": [u,v], "model": [x,y,z]}, ...]}      (check_points optional)
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace loupe {
class JsonNode;
}

namespace loupe::calib {

struct LinePair {
  std::array<Eigen::Vector2d, 2> image;  // endpoints of the real segment (px)
  std::array<Eigen::Vector3d, 2> model;  // two points of the model segment (mm, world)
};

struct CheckPoint {
  Eigen::Vector2d image;  // px
  Eigen::Vector3d model;  // mm, world
};

struct LinePairSet {
  std::vector<LinePair> pairs;
  std::vector<CheckPoint> check_points;
};

struct LinePairLimits {
  std::size_t min_pairs = 4;          // paper 002: 7 parameters need at least 4 pairs
  double min_image_length_px = 1.0;   // shorter image segments have no usable direction
  double min_model_length_mm = 1e-6;  // coincident model points define no line
};

// Throws loupe::Error naming `where` and the offending entry (e.g. "pairs.json: pairs[2].image:
// degenerate segment (endpoints 0.2 px apart)") for too few pairs, non-finite values and
// degenerate segments.
void validate_line_pairs(const LinePairSet& set, const std::string& where,
                         const LinePairLimits& limits = {});

// Reads a pairs document; every error names the file and the key. Validates as above.
LinePairSet line_pairs_from_json(const JsonNode& root, const LinePairLimits& limits = {});
LinePairSet load_line_pairs(const std::filesystem::path& file, const LinePairLimits& limits = {});

// The same document (full double precision), e.g. for writing test data or a bench capture.
nlohmann::json line_pairs_to_json(const LinePairSet& set);
void save_line_pairs(const LinePairSet& set, const std::filesystem::path& file);

}  // namespace loupe::calib
