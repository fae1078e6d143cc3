#pragma once
// The baseline the step-wise calibration is measured against: one Levenberg-Marquardt run on all
// of psi (E, alpha, beta, gamma, alpha_x, alpha_y, s) at once from the same start, on the same
// weighted normal distances h of eq (9). Same report as calibrate_virtual_camera, with a single
// stage named "one-shot".
#include <optional>

#include "calib/virtual_calibration.h"

namespace loupe::calib {

VirtualCalibrationResult calibrate_virtual_camera_one_shot(const LinePairSet& pairs,
                                                           const PinholeIntrinsics& intrinsics,
                                                           const std::optional<VirtualPsi>& start,
                                                           const VirtualCalibrationOptions& options = {});

}  // namespace loupe::calib
