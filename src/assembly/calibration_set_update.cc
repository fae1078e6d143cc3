#include "assembly/calibration_set_update.h"

#include "core/error.h"

namespace loupe::assembly {

calib::CalibrationSet update_calibration_set(const std::filesystem::path& set_file, const std::string& bench_name,
                                             const std::function<void(calib::CalibrationSet&)>& change) {
  if (set_file.empty()) throw Error("not saved: no calibration set file given");
  calib::CalibrationSet set;
  if (std::filesystem::exists(set_file)) {
    try {
      set = calib::load_calibration_set(set_file);
    } catch (const Error& e) {
      throw Error(std::string("not saved: the calibration set there cannot be read, and is left as it is: ") + e.what());
    }
  } else {
    set.bench_name = bench_name;
  }
  change(set);
  set.created_utc.clear();  // stamped now by save
  try {
    calib::save_calibration_set(set, set_file);
  } catch (const Error& e) {
    throw Error(std::string("not saved: ") + e.what());
  }
  return set;
}

}  // namespace loupe::assembly
