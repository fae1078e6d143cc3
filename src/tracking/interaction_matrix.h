#pragma once
// Analytic interaction matrices (image Jacobians) for the registration servo (paper 002, §IV.A,
// eqs 13-16), generalised from the paper's case (beta = gamma = 0, the rod moving along Z_w only,
// the eye translating in X_w, Y_w) to the full 6-DOF motion of a rigid object.
//
// The object's motion is a twist (v, w) in world coordinates about a rotation centre c (world):
// a point X of the object moves as dX/dt = v + w x (X - c). One servo step with V of eq (18)
// applies it as X' = c + Exp(w) (X - c) + v (apply_twist).
//
// Pixel interaction matrices are d(u, v)/d(v, w) in OpenCV pixels, through the camera's full
// projection (pinhole with skew and OpenCV's 5-term distortion, or telecentric). The point-to-line
// form is the derivative of the signed distance n . s_o of a projected point to a fixed image line
// with unit normal n: the feature of the contour and line modalities.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/camera.h"
#include "core/virtual_camera.h"

namespace loupe::tracking {

using Matrix26 = Eigen::Matrix<double, 2, 6>;
using Matrix16 = Eigen::Matrix<double, 1, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// d pixel / d point_in_cam for the camera's projection. Throws loupe::Error for a pinhole camera
// and a point at z <= 0 (behind the camera).
Eigen::Matrix<double, 2, 3> pixel_jacobian(const Camera& camera, const Eigen::Vector3d& point_in_cam);

// d X / d (v, w) = [I | -[X - c]x] for the twist convention above.
Eigen::Matrix<double, 3, 6> point_velocity_matrix(const Eigen::Vector3d& point_in_world,
                                                  const Eigen::Vector3d& centre_in_world);

// d(u, v) / d(v, w) of the image of a point of the object.
Matrix26 point_interaction_matrix(const Camera& camera, const Eigen::Vector3d& point_in_world,
                                  const Eigen::Vector3d& centre_in_world);

// d(n . s_o) / d(v, w) for a unit image direction n (the normal of a fixed image line): the
// interaction matrix of a point-to-line distance. Same throws as pixel_jacobian.
Matrix16 point_to_line_interaction_matrix(const Camera& camera, const Eigen::Vector3d& point_in_world,
                                          const Eigen::Vector3d& centre_in_world,
                                          const Eigen::Vector2d& line_normal);

// Paper 002's virtual camera in normalised device coordinates: d(x_n, y_n) / d(v, w, dE), the
// object twist (6 columns) followed by the eye's translation velocity dE in world (3 columns),
// the camera's angles held constant (the paper's "calibrated" camera), for any alpha, beta, gamma.
// With beta = gamma = 0 its columns (v_z, dE_x, dE_y) are eq (15) (interaction_matrix_eq15).
// Throws loupe::Error for a point at w_c = 0.
Eigen::Matrix<double, 2, 9> ndc_interaction_matrix(const VirtualCamera& camera,
                                                   const Eigen::Vector3d& point_in_world,
                                                   const Eigen::Vector3d& centre_in_world);

// The pose after a twist (v, w) about centre c (world): X' = c + Exp(w) (X - c) + v for every
// point X of the object. To first order this is dX = v + w x (X - c).
Eigen::Isometry3d apply_twist(const Eigen::Isometry3d& world_from_model, const Vector6d& twist,
                              const Eigen::Vector3d& centre_in_world);

}  // namespace loupe::tracking
