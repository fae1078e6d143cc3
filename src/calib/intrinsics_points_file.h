#pragma once
// Given correspondences for the intrinsics calibration, for targets no detector finds (the
// command's --points FILE.json):
//   {"image_size": [w, h],
//    "views": [{"object_points": [[x, y, z], ...]   (mm, target frame)
//               "image_points": [[u, v], ...]},     (px, OpenCV's pixel convention)
//              ...]}
// Optional per view: "name" (a label for reports; default "views[i]").
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "calib/intrinsics_calibration.h"

namespace loupe::calib {

struct PointsFile {
  cv::Size image_size;
  std::vector<CalibrationView> views;
};

// Throws loupe::Error naming the file and the key path (e.g. "p.json: views[2].image_points[7]:
// expected 2 numbers, got 3") on any missing key, wrong shape or count mismatch.
PointsFile load_points_file(const std::filesystem::path& file);

}  // namespace loupe::calib
