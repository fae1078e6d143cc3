#include "calib/virtual_line_model.h"

#include <cmath>
#include <unsupported/Eigen/AutoDiff>

#include "core/error.h"
#include "core/pose.h"

namespace loupe::calib {
namespace {

using Derivatives = Eigen::Matrix<double, kPsiSize, 1>;
using Dual = Eigen::AutoDiffScalar<Derivatives>;

template <typename T>
Eigen::Matrix<T, 3, 3> world_from_eye(const T& alpha, const T& beta, const T& gamma) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<T, 3, 3> rz, ry, rx;
  const T ca = cos(alpha), sa = sin(alpha), cb = cos(beta), sb = sin(beta), cg = cos(gamma),
          sg = sin(gamma);
  const T zero(0.0), one(1.0);
  rz << cg, -sg, zero, sg, cg, zero, zero, zero, one;
  ry << cb, zero, sb, zero, one, zero, -sb, zero, cb;
  rx << one, zero, zero, zero, ca, -sa, zero, sa, ca;
  return rz * ry * rx;
}

template <typename T>
Eigen::Matrix<T, 2, 1> project_t(const Eigen::Matrix<T, kPsiSize, 1>& p, double u0, double v0,
                                 const Eigen::Vector3d& x) {
  const Eigen::Matrix<T, 3, 3> r = world_from_eye<T>(p[kAlpha], p[kBeta], p[kGamma]);
  const Eigen::Matrix<T, 3, 1> d(T(x.x()) - p[kEx], T(x.y()) - p[kEy], T(x.z()) - p[kEz]);
  const Eigen::Matrix<T, 3, 1> e = r.transpose() * d;  // eye frame (GL: y up, z backwards)
  const T cx = e[0], cy = -e[1], cz = -e[2];           // OpenCV camera frame
  const T xn = cx / cz, yn = cy / cz;
  return {p[kAlphaX] * xn + p[kSkew] * yn + T(u0), p[kAlphaY] * yn + T(v0)};
}

template <typename T>
T eq9(const Eigen::Matrix<T, 2, 1>& s1, const Eigen::Matrix<T, 2, 1>& s2, const Eigen::Vector2d& uv) {
  using std::sqrt;
  const T a = s2.y() - s1.y();
  const T b = s1.x() - s2.x();
  const T c = s2.x() * s1.y() - s1.x() * s2.y();
  const T m = sqrt(a * a + b * b);
  return (a * T(uv.x()) + b * T(uv.y()) + c) / m;
}

}  // namespace

Eigen::Matrix<double, 9, 1> VirtualPsi::vector() const {
  Eigen::Matrix<double, 9, 1> v;
  v << eye.x(), eye.y(), eye.z(), alpha, beta, gamma, alpha_x, alpha_y, s;
  return v;
}

VirtualPsi VirtualPsi::from_vector(const Eigen::Matrix<double, 9, 1>& v) {
  VirtualPsi p;
  p.eye = v.head<3>();
  p.alpha = v[kAlpha];
  p.beta = v[kBeta];
  p.gamma = v[kGamma];
  p.alpha_x = v[kAlphaX];
  p.alpha_y = v[kAlphaY];
  p.s = v[kSkew];
  return p;
}

const char* psi_name(int index) {
  static const char* names[kPsiSize] = {"Ex_mm",     "Ey_mm",      "Ez_mm",      "alpha_rad", "beta_rad",
                                        "gamma_rad", "alpha_x_px", "alpha_y_px", "s_px"};
  LOUPE_CHECK(index >= 0 && index < kPsiSize, "psi index out of range");
  return names[index];
}

PinholeView pinhole_from_psi(const VirtualPsi& psi, double u0, double v0) {
  PinholeView out;
  out.intrinsics.fx = psi.alpha_x;
  out.intrinsics.fy = psi.alpha_y;
  out.intrinsics.s = psi.s;
  out.intrinsics.cx = u0;
  out.intrinsics.cy = v0;
  const Eigen::Matrix3d r = world_from_eye<double>(psi.alpha, psi.beta, psi.gamma);
  const Eigen::Matrix3d flip = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  const Eigen::Matrix3d cam_from_world_rot = flip * r.transpose();
  out.cam_from_world = make_isometry(cam_from_world_rot, -(cam_from_world_rot * psi.eye));
  return out;
}

VirtualPsi psi_from_pinhole(const PinholeIntrinsics& k, const Eigen::Isometry3d& cam_from_world) {
  const Eigen::Matrix3d flip = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  const Eigen::Matrix3d world_from_eye_rot = (flip * cam_from_world.linear()).transpose();
  VirtualPsi psi;
  psi.eye = -(cam_from_world.linear().transpose() * cam_from_world.translation());
  const Eigen::Vector3d zyx = euler_zyx_from_rotation(world_from_eye_rot);
  psi.gamma = zyx[0];
  psi.beta = zyx[1];
  psi.alpha = zyx[2];
  psi.alpha_x = k.fx;
  psi.alpha_y = k.fy;
  psi.s = k.s;
  return psi;
}

VirtualCamera virtual_camera_from_psi(const VirtualPsi& psi, double u0, double v0, int width,
                                      int height, double near_mm, double far_mm) {
  const PinholeView view = pinhole_from_psi(psi, u0, v0);
  return VirtualCamera::from_pinhole(view.intrinsics, view.cam_from_world, width, height, near_mm,
                                     far_mm);
}

Eigen::Vector2d project_psi(const VirtualPsi& psi, double u0, double v0, const Eigen::Vector3d& x) {
  return project_t<double>(psi.vector(), u0, v0, x);
}

double normal_distance_eq9(const Eigen::Vector2d& xs1, const Eigen::Vector2d& xs2,
                           const Eigen::Vector2d& uv) {
  return eq9<double>(xs1, xs2, uv);
}

std::vector<std::array<double, 2>> normal_distances(const VirtualPsi& psi, double u0, double v0,
                                                    const std::vector<LinePair>& pairs) {
  std::vector<std::array<double, 2>> h;
  h.reserve(pairs.size());
  for (const LinePair& p : pairs) {
    const Eigen::Vector2d s1 = project_psi(psi, u0, v0, p.model[0]);
    const Eigen::Vector2d s2 = project_psi(psi, u0, v0, p.model[1]);
    h.push_back({normal_distance_eq9(s1, s2, p.image[0]), normal_distance_eq9(s1, s2, p.image[1])});
  }
  return h;
}

void weighted_residuals(const VirtualPsi& psi, double u0, double v0,
                        const std::vector<LinePair>& pairs, double sigma_px,
                        const std::vector<int>& active, Eigen::VectorXd* residuals,
                        Eigen::MatrixXd* jacobian) {
  LOUPE_CHECK(sigma_px > 0.0, "sigma_px must be positive");
  const Eigen::Index m = 2 * static_cast<Eigen::Index>(pairs.size());
  if (residuals != nullptr) residuals->resize(m);
  if (jacobian == nullptr) {
    for (std::size_t j = 0; j < pairs.size(); ++j) {
      const Eigen::Vector2d s1 = project_psi(psi, u0, v0, pairs[j].model[0]);
      const Eigen::Vector2d s2 = project_psi(psi, u0, v0, pairs[j].model[1]);
      for (int l = 0; l < 2; ++l) {
        if (residuals != nullptr) (*residuals)[2 * j + l] = eq9<double>(s1, s2, pairs[j].image[l]) / sigma_px;
      }
    }
    return;
  }
  jacobian->resize(m, static_cast<Eigen::Index>(active.size()));
  const Eigen::Matrix<double, kPsiSize, 1> v = psi.vector();
  Eigen::Matrix<Dual, kPsiSize, 1> p;
  for (int i = 0; i < kPsiSize; ++i) p[i] = Dual(v[i], kPsiSize, i);
  for (std::size_t j = 0; j < pairs.size(); ++j) {
    const Eigen::Matrix<Dual, 2, 1> s1 = project_t<Dual>(p, u0, v0, pairs[j].model[0]);
    const Eigen::Matrix<Dual, 2, 1> s2 = project_t<Dual>(p, u0, v0, pairs[j].model[1]);
    for (int l = 0; l < 2; ++l) {
      const Dual h = eq9<Dual>(s1, s2, pairs[j].image[l]);
      const Eigen::Index row = 2 * static_cast<Eigen::Index>(j) + l;
      if (residuals != nullptr) (*residuals)[row] = h.value() / sigma_px;
      for (std::size_t c = 0; c < active.size(); ++c) {
        (*jacobian)(row, static_cast<Eigen::Index>(c)) = h.derivatives()[active[c]] / sigma_px;
      }
    }
  }
}

Eigen::Vector2d ideal_pixel(const PinholeIntrinsics& k, const Eigen::Vector2d& pixel) {
  if (!k.has_distortion()) return pixel;
  // Normalised distorted point: inverse of u = fx x + s y + cx, v = fy y + cy.
  const double y = (pixel.y() - k.cy) / k.fy;
  const double x = (pixel.x() - k.cx - k.s * y) / k.fx;
  const Eigen::Vector2d xu = k.undistort({x, y});
  return {k.fx * xu.x() + k.s * xu.y() + k.cx, k.fy * xu.y() + k.cy};
}

LinePairSet undistort_line_pairs(const LinePairSet& set, const PinholeIntrinsics& k) {
  if (!k.has_distortion()) return set;
  LinePairSet out = set;
  for (LinePair& p : out.pairs) {
    for (auto& e : p.image) e = ideal_pixel(k, e);
  }
  for (CheckPoint& c : out.check_points) c.image = ideal_pixel(k, c.image);
  return out;
}

std::vector<double> check_point_errors(const VirtualPsi& psi, double u0, double v0,
                                       const std::vector<CheckPoint>& points) {
  std::vector<double> e;
  e.reserve(points.size());
  for (const CheckPoint& c : points) e.push_back((project_psi(psi, u0, v0, c.model) - c.image).norm());
  return e;
}

double average_of(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  double s = 0.0;
  for (double v : values) s += v;
  return s / static_cast<double>(values.size());
}

}  // namespace loupe::calib
