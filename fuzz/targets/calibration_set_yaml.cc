// A calibration set (calib/calibration_set), as a bench's "calibration" or the wizard reads it.
#include "calib/calibration_set.h"
#include "fuzz/fuzz_target.h"

LOUPE_FUZZ_TARGET(calibration_set_yaml) {
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "input/calibration_set.yml");
  loupe::fuzz::read_or_refuse([&] { loupe::calib::load_calibration_set(file); });
}
