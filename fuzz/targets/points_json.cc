// The given correspondences of `loupe calib intrinsics --points`.
#include "calib/intrinsics_points_file.h"
#include "fuzz/fuzz_target.h"

LOUPE_FUZZ_TARGET(points_json) {
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "input/points.json");
  loupe::fuzz::read_or_refuse([&] { loupe::calib::load_points_file(file); });
}
