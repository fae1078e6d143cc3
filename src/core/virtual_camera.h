#pragma once
// The OpenGL virtual camera of paper 002 (eqs 1-5), and its exact conversion to and from the
// pinhole model (OpenCV convention) used everywhere else.
//
// Frames and conventions (paper 002, Section II.C and eq 13):
//   - World: Z_w up. Eye frame (X_V, Y_V, Z_V) is OpenGL's: X right, Y up, Z backwards; the camera
//     looks along -Z_V, and w_c = -z_eye is the perspective divisor of eq (1).
//   - M_v^o (eq 5) = [R | E; 0 0 0 1] maps eye coordinates to world coordinates: its rotation
//     columns are X^V, Y^V, Z^V in world coordinates, its translation the eye E.
//     M_v = (M_v^o)^-1 (eq 4).
//   - R = Rz(gamma) * Ry(beta) * Rx(alpha): rotate gamma about Z, then beta about the new Y, then
//     alpha about the newest X (the paper's sequence gamma -> beta -> alpha, i.e. successive
//     glRotate calls). With beta = gamma = 0 this gives eq (13): eye_from_world = Rx(alpha)^T.
//     Camera 3 of the paper (alpha = 45 deg) looks along (0, sin a, -cos a): 45 deg below +Y_w.
//   - P_p (eq 3): P1 = 1 / (ar * tan(VFOV/2)) (erratum: the OCR lost the brackets),
//     P2 = 1 / tan(VFOV/2), third row from near/far.
//   - V (eq 2): x_s = (r-l)/2 x_n + (r+l)/2, y_s = (t-b)/2 y_n + (t+b)/2. Its third row is zero as
//     printed, so z_s = 0: depth is only available as z_n (ndc_from_world).
//   - Screen (GL window) coordinates: origin at the bottom-left corner of the window, y up, the
//     centre of pixel (i, j) at (i + 0.5, j + 0.5). OpenCV pixels (origin top-left, v down, centre
//     of pixel (0,0) at (0,0)) are u = x_s - 0.5, v = height - y_s - 0.5.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/pinhole_camera.h"

namespace loupe {

// A pinhole camera in OpenCV's convention (x right, y down, z forward).
struct PinholeView {
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
};

struct VirtualCamera {
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();  // E (mm, world)
  double alpha = 0.0, beta = 0.0, gamma = 0.0;    // Euler angles (rad), see above
  double vfov = 0.5;                              // vertical field of view (rad)
  double aspect = 1.0;                            // ar
  double near_mm = 1.0, far_mm = 1000.0;          // n, f
  // Viewport (eq 2) in GL window coordinates.
  double l_w = 0.0, r_w = 640.0, b_w = 0.0, t_w = 480.0;
  int width = 640, height = 480;  // window (framebuffer) size in pixels

  // Throws loupe::Error unless 0 < vfov < pi, aspect > 0, 0 < near < far, r > l, t > b and the
  // window size is positive.
  void validate() const;

  double p1() const;  // 1 / (ar tan(VFOV/2))
  double p2() const;  // 1 / tan(VFOV/2)

  Eigen::Matrix3d world_from_eye_rotation() const;  // R (columns X^V, Y^V, Z^V)
  Eigen::Isometry3d world_from_eye() const;         // M_v^o
  Eigen::Isometry3d eye_from_world() const;         // M_v

  Eigen::Matrix4d view_matrix_in_camera() const;  // M_v^o, eq (5)
  Eigen::Matrix4d view_matrix() const;            // M_v, eq (4)
  Eigen::Matrix4d projection_matrix() const;      // P_p, eq (3)
  Eigen::Matrix4d viewport_matrix() const;        // V, eq (2)

  // P_p M_v [p; 1] = (x_c, y_c, z_c, w_c); w_c > 0 for points in front of the eye.
  Eigen::Vector4d clip_from_world(const Eigen::Vector3d& point_in_world) const;
  // (x_n, y_n, z_n) = (x_c, y_c, z_c) / w_c. No clipping: points behind the eye (w_c < 0) give
  // mirrored values and w_c = 0 gives infinities, exactly as the formula does.
  Eigen::Vector3d ndc_from_world(const Eigen::Vector3d& point_in_world) const;
  // (x_s, y_s, z_s) of eq (1): (1/w_c) V P_p M_v [p; 1] (z_s = 0, see above).
  Eigen::Vector3d screen_from_world(const Eigen::Vector3d& point_in_world) const;
  // OpenCV pixel of a world point (screen_from_world, then the window y flip and half-pixel shift).
  Eigen::Vector2d pixel_from_world(const Eigen::Vector3d& point_in_world) const;

  // The same camera as a pinhole: cam_from_world = diag(1,-1,-1) * eye_from_world and
  //   fx = (r-l)/2 P1, fy = (t-b)/2 P2, cx = (r+l)/2 - 0.5, cy = height - 0.5 - (t+b)/2, s = 0.
  // Pixels agree with pixel_from_world for points in front of the camera.
  PinholeView to_pinhole() const;

  // Exact inverse of to_pinhole for a viewport the size of the window (r-l = width,
  // t-b = height), shifted so that the principal point lands at (cx, cy):
  //   vfov = 2 atan(height / (2 fy)), aspect = fy width / (fx height).
  // Throws loupe::Error for skew (|s| > 1e-12 fx) or distortion, which the paper's virtual
  // camera cannot represent, and for non-positive focal lengths, sizes or depth range.
  static VirtualCamera from_pinhole(const PinholeIntrinsics& intrinsics,
                                    const Eigen::Isometry3d& cam_from_world, int width, int height,
                                    double near_mm, double far_mm);
};

// GL window coordinates <-> OpenCV pixels for a window `height` pixels tall (the y flip and the
// half-pixel shift).
Eigen::Vector2d pixel_from_window(const Eigen::Vector2d& window_xy, int height);
Eigen::Vector2d window_from_pixel(const Eigen::Vector2d& pixel, int height);

// Interaction matrix of paper 002, eq (15), for beta = gamma = 0 (throws loupe::Error otherwise):
//   d(x_n, y_n)/d(v_z, dE_x, dE_y) at the object point `point_in_world` = g + X_o, where v_z moves
//   the object along Z_w and dE_x, dE_y move the eye along X_w, Y_w:
//   (1/w_c^2) [ x_c cos a              -P1 w_c   x_c sin a
//               w_c P2 sin a + y_c cos a   0     -w_c P2 cos a + y_c sin a ].
// Here x_c, y_c, w_c are the clip-space numerators and divisor of eq (13), i.e.
//   x_c = P1 (x_o + g_x - E_x),
//   y_c = P2 ((y_o + g_y - E_y) cos a + (z_o + g_z - E_z) sin a),
//   w_c = (y_o + g_y - E_y) sin a - (z_o + g_z - E_z) cos a,
// so x_n = x_c / w_c, y_n = y_c / w_c. (Eq 13 as printed has +E_z sin a in y_n; the matrix chain
// of eq 1 gives -E_z sin a. Its w_c and z_n agree with the chain.)
Eigen::Matrix<double, 2, 3> interaction_matrix_eq15(const VirtualCamera& camera,
                                                    const Eigen::Vector3d& point_in_world);

}  // namespace loupe
