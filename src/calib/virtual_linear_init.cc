#include "calib/virtual_linear_init.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>

#include "core/error.h"
#include "core/pose.h"

namespace loupe::calib {

VirtualPsi linear_initialisation(const std::vector<LinePair>& pairs, const PinholeIntrinsics& k) {
  const std::string who = "virtual calibration, linear initialisation: ";
  if (pairs.size() < 3) throw Error(who + "needs at least 3 line pairs");
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const LinePair& p : pairs) centre += p.model[0] + p.model[1];
  centre /= 2.0 * static_cast<double>(pairs.size());

  const Eigen::Matrix3d kt = k.K().transpose();
  std::vector<Eigen::Vector3d> ms;
  ms.reserve(pairs.size());
  const Eigen::Index rows = 2 * static_cast<Eigen::Index>(pairs.size());
  Eigen::MatrixXd a(rows, 5);
  Eigen::VectorXd b(rows);
  for (std::size_t j = 0; j < pairs.size(); ++j) {
    const LinePair& p = pairs[j];
    Eigen::Vector3d l = p.image[0].homogeneous().cross(p.image[1].homogeneous());
    l /= l.head<2>().norm();  // a u + b v + c = pixel distance
    Eigen::Vector3d m = kt * l;
    m.y() = -m.y();
    m.z() = -m.z();
    ms.push_back(m);
    for (int e = 0; e < 2; ++e) {
      const Eigen::Vector3d x = p.model[e] - centre;
      const Eigen::Index r = 2 * static_cast<Eigen::Index>(j) + e;
      a(r, 0) = m.y() * x.y() + m.z() * x.z();
      a(r, 1) = m.y() * x.z() - m.z() * x.y();
      a(r, 2) = -m.x();
      a(r, 3) = -m.y();
      a(r, 4) = -m.z();
      b[r] = -m.x() * x.x();
    }
  }
  // Column scaling for the rank test and the solve.
  Eigen::VectorXd scale(5);
  for (int c = 0; c < 5; ++c) scale[c] = a.col(c).norm() > 0 ? a.col(c).norm() : 1.0;
  const Eigen::MatrixXd as = a * scale.cwiseInverse().asDiagonal();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(as);
  const auto& sv = svd.singularValues();
  if (!(sv[4] > 1e-10 * sv[0])) {
    throw Error(who + "degenerate line configuration (the linear system has rank < 5; are the "
                "model lines parallel or coplanar with the eye?)");
  }
  const Eigen::VectorXd y = scale.cwiseInverse().cwiseProduct(as.colPivHouseholderQr().solve(b));
  const double alpha = std::atan2(y[1], y[0]);

  // E with alpha fixed: (Rx(alpha) m)^T E = (Rx(alpha) m)^T X.
  const Eigen::Matrix3d rx = rot_x(alpha);
  Eigen::MatrixXd ae(rows, 3);
  Eigen::VectorXd be(rows);
  for (std::size_t j = 0; j < pairs.size(); ++j) {
    const Eigen::Vector3d n = rx * ms[j];
    for (int e = 0; e < 2; ++e) {
      const Eigen::Index r = 2 * static_cast<Eigen::Index>(j) + e;
      ae.row(r) = n.transpose();
      be[r] = n.dot(pairs[j].model[e] - centre);
    }
  }
  const Eigen::Vector3d eye = ae.colPivHouseholderQr().solve(be);
  if (!eye.allFinite() || !std::isfinite(alpha)) throw Error(who + "no finite solution");

  VirtualPsi psi;
  psi.eye = eye + centre;
  psi.alpha = alpha;
  psi.alpha_x = k.fx;
  psi.alpha_y = k.fy;
  psi.s = k.s;
  // The scene must be in front of the camera.
  int behind = 0;
  const PinholeView view = pinhole_from_psi(psi, k.cx, k.cy);
  for (const LinePair& p : pairs) {
    for (const auto& x : p.model) behind += (view.cam_from_world * x).z() <= 0.0 ? 1 : 0;
  }
  if (behind > 0) {
    throw Error(who + std::to_string(behind) +
                " model points lie behind the camera found (inconsistent pairs?)");
  }
  return psi;
}

}  // namespace loupe::calib
