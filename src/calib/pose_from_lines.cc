#include "calib/pose_from_lines.h"

#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/line2d.h"

namespace loupe::calib {

PoseFromLinesResult refine_pose_from_lines(const LinePairSet& pairs, const PinholeIntrinsics& k,
                                           const Eigen::Isometry3d& start, double rotation_sigma_rad,
                                           double position_sigma_mm) {
  if (!(rotation_sigma_rad > 0) || !(position_sigma_mm > 0)) {
    throw Error("pose from lines: the prior's sigmas must be positive");
  }
  if (pairs.pairs.size() < 3) throw Error("pose from lines: " + std::to_string(pairs.pairs.size()) + " pairs (3 needed)");
  Eigen::Isometry3d cam_from_world = start;
  std::vector<std::array<Eigen::Vector2d, 2>> ideal;  // undistorted normalised endpoints
  for (const auto& p : pairs.pairs) {
    std::array<Eigen::Vector2d, 2> e;
    for (int i = 0; i < 2; ++i) {
      const double y = (p.image[i].y() - k.cy) / k.fy;
      e[i] = k.undistort({(p.image[i].x() - k.cx - k.s * y) / k.fx, y});
    }
    ideal.push_back(e);
  }
  auto residuals = [&](const Eigen::Isometry3d& pose) {
    Eigen::VectorXd r(2 * static_cast<int>(pairs.pairs.size()));
    for (std::size_t j = 0; j < pairs.pairs.size(); ++j) {
      const Eigen::Vector3d a = pose * pairs.pairs[j].model[0], b = pose * pairs.pairs[j].model[1];
      const Line2d l = Line2d::through_points(a.head<2>() / a.z(), b.head<2>() / b.z());
      for (int i = 0; i < 2; ++i) r(2 * static_cast<int>(j) + i) = k.fx * l.signed_distance(ideal[j][i]);
    }
    return r;
  };
  auto moved = [](const Eigen::Isometry3d& pose, const Eigen::Matrix<double, 6, 1>& x) {
    Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
    if (x.head<3>().norm() > 0) d.linear() = Eigen::AngleAxisd(x.head<3>().norm(), x.head<3>().normalized()).toRotationMatrix();
    d.translation() = x.tail<3>();
    return Eigen::Isometry3d(d * pose);
  };
  Eigen::Matrix<double, 6, 1> total = Eigen::Matrix<double, 6, 1>::Zero();  // from the start
  Eigen::Matrix<double, 6, 1> prior_w;
  prior_w << Eigen::Vector3d::Constant(1.0 / rotation_sigma_rad), Eigen::Vector3d::Constant(1.0 / position_sigma_mm);
  for (int it = 0; it < 20; ++it) {
    const Eigen::VectorXd r0 = residuals(cam_from_world);
    Eigen::MatrixXd j(r0.size(), 6);
    for (int c = 0; c < 6; ++c) {
      Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
      x(c) = c < 3 ? 1e-7 : 1e-6;
      j.col(c) = (residuals(moved(cam_from_world, x)) - r0) / x(c);
    }
    const Eigen::Matrix<double, 6, 6> w = prior_w.cwiseProduct(prior_w).asDiagonal();
    const Eigen::Matrix<double, 6, 1> step =
        (j.transpose() * j + w).ldlt().solve(-j.transpose() * r0 - w * total);
    cam_from_world = moved(cam_from_world, step);
    total += step;
    if (step.head<3>().norm() < 1e-10 && step.tail<3>().norm() < 1e-8) break;
  }
  const Eigen::VectorXd r = residuals(cam_from_world);
  PoseFromLinesResult out;
  out.cam_from_world = cam_from_world;
  out.rms_px = std::sqrt(r.squaredNorm() / static_cast<double>(r.size()));
  for (std::size_t j = 0; j < pairs.pairs.size(); ++j) out.h_px.push_back({r(2 * static_cast<int>(j)), r(2 * static_cast<int>(j) + 1)});
  return out;
}


}  // namespace loupe::calib
