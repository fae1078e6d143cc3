#include "calib/virtual_calibration_io.h"

#include <cmath>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/units.h"

namespace loupe::calib {
namespace {

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

double finite(const JsonNode& n) {
  const double v = n.as_double();
  if (!std::isfinite(v)) n.fail("expected a finite number");
  return v;
}

}  // namespace

nlohmann::json psi_to_json(const VirtualPsi& psi, double u0, double v0) {
  return {{"Ex_mm", psi.eye.x()},
          {"Ey_mm", psi.eye.y()},
          {"Ez_mm", psi.eye.z()},
          {"alpha_deg", rad_to_deg(psi.alpha)},
          {"beta_deg", rad_to_deg(psi.beta)},
          {"gamma_deg", rad_to_deg(psi.gamma)},
          {"alpha_x_px", psi.alpha_x},
          {"alpha_y_px", psi.alpha_y},
          {"s_px", psi.s},
          {"u0_px", u0},
          {"v0_px", v0}};
}

nlohmann::json virtual_calibration_to_json(const VirtualCalibrationResult& r) {
  nlohmann::json j;
  j["cam_from_world"] = matrix_json(r.cam_from_world.matrix());
  j["K"] = matrix_json(r.intrinsics.K());
  j["distortion"] = r.intrinsics.distortion;
  j["psi"] = psi_to_json(r.psi, r.u0, r.v0);
  j["initialisation"] = r.initialisation;
  j["initial_psi"] = psi_to_json(r.initial_psi, r.u0, r.v0);
  j["residual_px"] = r.residual_px;
  j["h_px"] = nlohmann::json::array();
  for (const auto& h : r.h_px) j["h_px"].push_back({h[0], h[1]});
  if (r.check_point_error_px) {
    j["check_points"] = {{"count", r.check_point_errors_px.size()},
                         {"avg_error_px", *r.check_point_error_px},
                         {"errors_px", r.check_point_errors_px}};
  }
  nlohmann::json cov;
  cov["parameters"] = r.covariance_parameters;
  cov["matrix"] = matrix_json(r.covariance);
  for (std::size_t i = 0; i < r.covariance_parameters.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    cov["std_dev"][r.covariance_parameters[i]] = std::sqrt(std::max(0.0, r.covariance(k, k)));
  }
  cov["variance_factor"] = r.variance_factor;
  cov["rank"] = r.covariance_rank;
  j["covariance"] = cov;
  j["stages"] = nlohmann::json::array();
  for (const auto& s : r.stages) {
    j["stages"].push_back({{"name", s.name},
                           {"parameters", s.parameters},
                           {"iterations", s.iterations},
                           {"rms_before_px", s.rms_before_px},
                           {"rms_after_px", s.rms_after_px},
                           {"converged", s.converged},
                           {"stop_reason", s.stop_reason}});
  }
  return j;
}

VirtualPsi virtual_start_from_json(const JsonNode& root) {
  if (const auto p = root.find("psi")) {
    VirtualPsi psi;
    psi.eye = {finite(p->at("Ex_mm")), finite(p->at("Ey_mm")), finite(p->at("Ez_mm"))};
    psi.alpha = deg_to_rad(finite(p->at("alpha_deg")));
    psi.beta = deg_to_rad(finite(p->at("beta_deg")));
    psi.gamma = deg_to_rad(finite(p->at("gamma_deg")));
    psi.alpha_x = finite(p->at("alpha_x_px"));
    psi.alpha_y = finite(p->at("alpha_y_px"));
    psi.s = finite(p->at("s_px"));
    if (!(psi.alpha_x > 0.0)) p->at("alpha_x_px").fail("must be positive");
    if (!(psi.alpha_y > 0.0)) p->at("alpha_y_px").fail("must be positive");
    return psi;
  }
  if (root.has("cam_from_world") && root.has("K")) {
    const Eigen::Isometry3d cam_from_world = root.at("cam_from_world").as_isometry();
    const JsonNode kn = root.at("K");
    const Eigen::Matrix3d k = kn.as_matrix(3, 3);
    if (!(k(0, 0) > 0.0 && k(1, 1) > 0.0) || k(1, 0) != 0.0 || k(2, 0) != 0.0 || k(2, 1) != 0.0 || k(2, 2) != 1.0) {
      kn.fail("expected a camera matrix [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
    }
    return psi_from_pinhole(PinholeIntrinsics::from_K(k), cam_from_world);
  }
  root.fail("expected a \"psi\" object, or \"cam_from_world\" (4x4) with \"K\" (3x3)");
}

}  // namespace loupe::calib
