#include "calib/virtual_calibration.h"

#include <cmath>
#include <unsupported/Eigen/AutoDiff>

#include "calib/virtual_linear_init.h"
#include "core/error.h"
#include "core/log.h"
#include "core/pose.h"

namespace loupe::calib {
namespace {

double rms(const Eigen::VectorXd& weighted, double sigma) {
  if (weighted.size() == 0) return 0.0;
  return sigma * std::sqrt(weighted.squaredNorm() / static_cast<double>(weighted.size()));
}

// The residual function of a stage: the active entries of psi vary, the rest stay at `base`.
ResidualFunction stage_function(const LinePairSet& ideal, double u0, double v0, const VirtualPsi& base,
                                const std::vector<int>& active, double sigma) {
  return [&ideal, u0, v0, base, active, sigma](const Eigen::VectorXd& x, Eigen::VectorXd* r,
                                               Eigen::MatrixXd* j) {
    Eigen::Matrix<double, kPsiSize, 1> v = base.vector();
    for (std::size_t i = 0; i < active.size(); ++i) v[active[i]] = x[static_cast<Eigen::Index>(i)];
    weighted_residuals(VirtualPsi::from_vector(v), u0, v0, ideal.pairs, sigma, active, r, j);
  };
}

Eigen::VectorXd gather(const VirtualPsi& psi, const std::vector<int>& active) {
  const Eigen::Matrix<double, kPsiSize, 1> v = psi.vector();
  Eigen::VectorXd x(static_cast<Eigen::Index>(active.size()));
  for (std::size_t i = 0; i < active.size(); ++i) x[static_cast<Eigen::Index>(i)] = v[active[i]];
  return x;
}

VirtualPsi scatter(const VirtualPsi& base, const std::vector<int>& active, const Eigen::VectorXd& x) {
  Eigen::Matrix<double, kPsiSize, 1> v = base.vector();
  for (std::size_t i = 0; i < active.size(); ++i) v[active[i]] = x[static_cast<Eigen::Index>(i)];
  return VirtualPsi::from_vector(v);
}

// --- The general refinement: cam_from_world = [R(w) R0 | -R(w) R0 E], K with all 5 entries. ---
constexpr int kFullSize = 11;  // wx wy wz Ex Ey Ez fx fy s cx cy
using FullDual = Eigen::AutoDiffScalar<Eigen::Matrix<double, kFullSize, 1>>;

template <typename T>
Eigen::Matrix<T, 3, 3> rotation_of_increment(const T& wx, const T& wy, const T& wz) {
  // Unit quaternion (1, w/2) / |.|: smooth everywhere, R ~ I + [w]x for small w.
  const T qw(1.0), qx = wx / 2.0, qy = wy / 2.0, qz = wz / 2.0;
  const T n2 = qw * qw + qx * qx + qy * qy + qz * qz;
  Eigen::Matrix<T, 3, 3> r;
  r << qw * qw + qx * qx - qy * qy - qz * qz, 2.0 * (qx * qy - qw * qz), 2.0 * (qx * qz + qw * qy),
      2.0 * (qx * qy + qw * qz), qw * qw - qx * qx + qy * qy - qz * qz, 2.0 * (qy * qz - qw * qx),
      2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), qw * qw - qx * qx - qy * qy + qz * qz;
  return r / n2;
}

template <typename T>
Eigen::Matrix<T, 2, 1> project_full(const Eigen::Matrix<T, kFullSize, 1>& p, const Eigen::Matrix3d& r0,
                                    const Eigen::Vector3d& x) {
  const Eigen::Matrix<T, 3, 3> r = rotation_of_increment<T>(p[0], p[1], p[2]) * r0.cast<T>();
  const Eigen::Matrix<T, 3, 1> d(T(x.x()) - p[3], T(x.y()) - p[4], T(x.z()) - p[5]);
  const Eigen::Matrix<T, 3, 1> c = r * d;
  const T xn = c[0] / c[2], yn = c[1] / c[2];
  return {p[6] * xn + p[8] * yn + p[9], p[7] * yn + p[10]};
}

template <typename T>
T eq9_t(const Eigen::Matrix<T, 2, 1>& s1, const Eigen::Matrix<T, 2, 1>& s2, const Eigen::Vector2d& uv) {
  using std::sqrt;
  const T a = s2.y() - s1.y(), b = s1.x() - s2.x(), c = s2.x() * s1.y() - s1.x() * s2.y();
  return (a * T(uv.x()) + b * T(uv.y()) + c) / sqrt(a * a + b * b);
}

}  // namespace

void VirtualCalibrationOptions::check() const {
  if (!(endpoint_sigma_px > 0.0 && std::isfinite(endpoint_sigma_px))) {
    throw Error("virtual calibration options: endpoint_sigma_px must be positive");
  }
  solver.check();
}

std::vector<int> all_psi_parameters(const VirtualCalibrationOptions& options) {
  std::vector<int> a = {kEx, kEy, kEz, kAlpha, kBeta, kGamma, kAlphaX, kAlphaY};
  if (options.estimate_skew) a.push_back(kSkew);
  return a;
}

void run_virtual_stages(const LinePairSet& ideal, double u0, double v0, const VirtualPsi& start,
                        const VirtualCalibrationOptions& options, VirtualCalibrationResult& result) {
  std::vector<int> active = {kEx, kEy, kEz, kAlpha, kAlphaX, kAlphaY};
  if (options.estimate_skew) active.push_back(kSkew);
  VirtualPsi psi = start;
  const double sigma = options.endpoint_sigma_px;
  const std::pair<const char*, int> stages[] = {{"alpha", -1}, {"beta", kBeta}, {"gamma", kGamma}};
  for (const auto& [name, added] : stages) {
    if (added >= 0) active.push_back(added);
    const ResidualFunction f = stage_function(ideal, u0, v0, psi, active, sigma);
    Eigen::VectorXd x = gather(psi, active);
    Eigen::VectorXd r0;
    f(x, &r0, nullptr);
    const SolverReport rep = gauss_newton(f, x, options.solver);
    psi = scatter(psi, active, x);
    Eigen::VectorXd r1;
    f(x, &r1, nullptr);
    VirtualCalibrationStage st;
    st.name = name;
    for (int i : active) st.parameters.push_back(psi_name(i));
    st.iterations = rep.iterations;
    st.rms_before_px = rms(r0, sigma);
    st.rms_after_px = rms(r1, sigma);
    st.psi_after = psi;
    st.converged = rep.converged;
    st.stop_reason = rep.stop_reason;
    LOUPE_LOG(kDebug, "virtual calibration stage " << name << ": " << rep.iterations << " iterations, rms h "
                                                   << st.rms_before_px << " -> " << st.rms_after_px << " px ("
                                                   << rep.stop_reason << ")");
    result.stages.push_back(st);
  }
  result.psi = psi;
  result.u0 = u0;
  result.v0 = v0;
}

void refine_full_pose_and_k(const LinePairSet& ideal, const VirtualCalibrationOptions& options,
                            VirtualCalibrationResult& result) {
  const PinholeView start = pinhole_from_psi(result.psi, result.u0, result.v0);
  const Eigen::Matrix3d r0 = start.cam_from_world.linear();
  const double sigma = options.endpoint_sigma_px;
  const std::vector<LinePair>& pairs = ideal.pairs;
  const ResidualFunction f = [&pairs, r0, sigma](const Eigen::VectorXd& x, Eigen::VectorXd* r, Eigen::MatrixXd* j) {
    const Eigen::Index m = 2 * static_cast<Eigen::Index>(pairs.size());
    r->resize(m);
    if (j != nullptr) j->resize(m, kFullSize);
    Eigen::Matrix<FullDual, kFullSize, 1> p;
    if (j != nullptr) {
      for (int i = 0; i < kFullSize; ++i) p[i] = FullDual(x[i], kFullSize, i);
    }
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (j == nullptr) {
        const Eigen::Matrix<double, kFullSize, 1> pd = x;
        const Eigen::Vector2d s1 = project_full<double>(pd, r0, pairs[k].model[0]);
        const Eigen::Vector2d s2 = project_full<double>(pd, r0, pairs[k].model[1]);
        for (int l = 0; l < 2; ++l) (*r)[2 * static_cast<Eigen::Index>(k) + l] = eq9_t<double>(s1, s2, pairs[k].image[l]) / sigma;
        continue;
      }
      const auto s1 = project_full<FullDual>(p, r0, pairs[k].model[0]);
      const auto s2 = project_full<FullDual>(p, r0, pairs[k].model[1]);
      for (int l = 0; l < 2; ++l) {
        const FullDual h = eq9_t<FullDual>(s1, s2, pairs[k].image[l]);
        const Eigen::Index row = 2 * static_cast<Eigen::Index>(k) + l;
        (*r)[row] = h.value() / sigma;
        j->row(row) = h.derivatives().transpose() / sigma;
      }
    }
  };
  Eigen::VectorXd x(kFullSize);
  const PinholeIntrinsics& k = start.intrinsics;
  x << 0, 0, 0, result.psi.eye.x(), result.psi.eye.y(), result.psi.eye.z(), k.fx, k.fy, k.s, k.cx, k.cy;
  Eigen::VectorXd r0v;
  f(x, &r0v, nullptr);
  const SolverReport rep = levenberg_marquardt(f, x, options.solver);
  Eigen::VectorXd r1;
  Eigen::MatrixXd j1;
  f(x, &r1, &j1);

  PinholeIntrinsics refined;
  refined.fx = x[6];
  refined.fy = x[7];
  refined.s = x[8];
  refined.cx = x[9];
  refined.cy = x[10];
  const Eigen::Matrix3d rot = rotation_of_increment<double>(x[0], x[1], x[2]) * r0;
  const Eigen::Vector3d eye = x.segment<3>(3);
  const Eigen::Isometry3d cam_from_world = make_isometry(rot, -(rot * eye));
  result.psi = psi_from_pinhole(refined, cam_from_world);
  result.u0 = refined.cx;
  result.v0 = refined.cy;

  VirtualCalibrationStage st;
  st.name = "full";
  st.parameters = {"wx_rad", "wy_rad", "wz_rad", "Ex_mm", "Ey_mm", "Ez_mm", "fx_px", "fy_px", "s_px", "cx_px", "cy_px"};
  st.iterations = rep.iterations;
  st.rms_before_px = rms(r0v, sigma);
  st.rms_after_px = rms(r1, sigma);
  st.psi_after = result.psi;
  st.converged = rep.converged;
  st.stop_reason = rep.stop_reason;
  result.stages.push_back(st);

  const Eigen::Index m = r1.size();
  result.variance_factor = (options.a_posteriori_variance && m > kFullSize)
                               ? r1.squaredNorm() / static_cast<double>(m - kFullSize)
                               : 1.0;
  result.covariance = result.variance_factor * inverse_normal_matrix(j1, &result.covariance_rank);
  result.covariance_parameters = st.parameters;
}

void finish_virtual_result(const LinePairSet& ideal, const PinholeIntrinsics& input,
                           const std::vector<int>& active, const VirtualCalibrationOptions& options,
                           VirtualCalibrationResult& result) {
  const PinholeView view = pinhole_from_psi(result.psi, result.u0, result.v0);
  result.cam_from_world = view.cam_from_world;
  result.intrinsics = view.intrinsics;
  result.intrinsics.distortion = input.distortion;
  result.h_px = normal_distances(result.psi, result.u0, result.v0, ideal.pairs);
  double s2 = 0.0;
  for (const auto& h : result.h_px) s2 += h[0] * h[0] + h[1] * h[1];
  result.residual_px = result.h_px.empty() ? 0.0 : std::sqrt(s2 / (2.0 * static_cast<double>(result.h_px.size())));
  result.check_point_errors_px = check_point_errors(result.psi, result.u0, result.v0, ideal.check_points);
  if (!ideal.check_points.empty()) result.check_point_error_px = average_of(result.check_point_errors_px);
  else result.check_point_error_px.reset();
  const bool full = !result.stages.empty() && result.stages.back().name == "full";
  if (!full) {
    Eigen::VectorXd r;
    Eigen::MatrixXd j;
    weighted_residuals(result.psi, result.u0, result.v0, ideal.pairs, options.endpoint_sigma_px, active, &r, &j);
    const auto p = static_cast<Eigen::Index>(active.size());
    result.variance_factor =
        (options.a_posteriori_variance && r.size() > p) ? r.squaredNorm() / static_cast<double>(r.size() - p) : 1.0;
    result.covariance = result.variance_factor * inverse_normal_matrix(j, &result.covariance_rank);
    result.covariance_parameters.clear();
    for (int i : active) result.covariance_parameters.push_back(psi_name(i));
  }
}

VirtualCalibrationResult calibrate_virtual_camera(const LinePairSet& pairs, const PinholeIntrinsics& intrinsics,
                                                  const std::optional<VirtualPsi>& start,
                                                  const VirtualCalibrationOptions& options) {
  options.check();
  validate_line_pairs(pairs, "virtual calibration", options.limits);
  if (!(intrinsics.fx > 0.0 && intrinsics.fy > 0.0)) {
    throw Error("virtual calibration: the intrinsics need positive focal lengths");
  }
  const LinePairSet ideal = undistort_line_pairs(pairs, intrinsics);
  VirtualCalibrationResult result;
  if (start) {
    result.initialisation = "given";
    result.initial_psi = *start;
  } else {
    result.initialisation = "linear";
    result.initial_psi = linear_initialisation(ideal.pairs, intrinsics);
  }
  VirtualPsi first = result.initial_psi;
  if (!options.estimate_skew && !start) first.s = intrinsics.s;
  run_virtual_stages(ideal, intrinsics.cx, intrinsics.cy, first, options, result);
  if (options.refine_full) refine_full_pose_and_k(ideal, options, result);
  finish_virtual_result(ideal, intrinsics, all_psi_parameters(options), options, result);
  return result;
}

}  // namespace loupe::calib
