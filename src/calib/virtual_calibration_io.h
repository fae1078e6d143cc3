#pragma once
// JSON for `loupe calib virtual`: the result document it writes, and the start (--init) it reads.
//
// Result: {"cam_from_world": 4x4 (mm), "K": 3x3, "distortion": [k1,k2,p1,p2,k3],
//          "psi": {"Ex_mm","Ey_mm","Ez_mm","alpha_deg","beta_deg","gamma_deg","alpha_x_px",
//                  "alpha_y_px","s_px","u0_px","v0_px"},
//          "initialisation": "linear"|"given", "initial_psi": {...},
//          "residual_px": rms h, "h_px": [[h1,h2], ...],
//          "check_points": {"count": n, "avg_error_px": e, "errors_px": [...]}   (when given)
//          "covariance": {"parameters": [names with units], "matrix": [[...]], "std_dev": {...},
//                         "variance_factor": f, "rank": r},
//          "stages": [{"name","parameters","iterations","rms_before_px","rms_after_px",
//                      "converged","stop_reason"}, ...]}
// Start: a "psi" object as above (u0_px, v0_px ignored: the intrinsics fix them), or
// "cam_from_world" (4x4) with "K" (3x3). A result file is a valid start.
#include <nlohmann/json.hpp>

#include "calib/virtual_calibration.h"

namespace loupe {
class JsonNode;
}

namespace loupe::calib {

nlohmann::json psi_to_json(const VirtualPsi& psi, double u0, double v0);
nlohmann::json virtual_calibration_to_json(const VirtualCalibrationResult& result);
// Throws loupe::Error naming the file and key when neither form is there or a value is bad.
VirtualPsi virtual_start_from_json(const JsonNode& root);

}  // namespace loupe::calib
