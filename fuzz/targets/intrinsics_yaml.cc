// An intrinsics file (`loupe calib virtual --intrinsics`): OpenCV FileStorage or ROS camera_info.
#include "calib/intrinsics_file.h"
#include "fuzz/fuzz_target.h"

LOUPE_FUZZ_TARGET(intrinsics_yaml) {
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "input/intrinsics.yml");
  loupe::fuzz::read_or_refuse([&] { loupe::calib::load_intrinsics_yaml(file); });
}
