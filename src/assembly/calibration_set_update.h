#pragma once
// What the calibration wizard saves goes into the bench's calibration set file: read it (or start
// a new one), change one entry, validate, write it back atomically. A set that exists but cannot
// be read is never overwritten: the save is refused with the reason, and the file stays as it is.
#include <filesystem>
#include <functional>
#include <string>

#include "calib/calibration_set.h"

namespace loupe::assembly {

// Throws loupe::Error starting "not saved: " with the reason; nothing is written then.
calib::CalibrationSet update_calibration_set(const std::filesystem::path& set_file, const std::string& bench_name,
                                             const std::function<void(calib::CalibrationSet&)>& change);

}  // namespace loupe::assembly
