#pragma once
// Poses are Eigen::Isometry3d named a_from_b (maps coordinates in frame b into frame a).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace loupe {

Eigen::Matrix3d rot_x(double angle_rad);
Eigen::Matrix3d rot_y(double angle_rad);
Eigen::Matrix3d rot_z(double angle_rad);

// Intrinsic Z-Y-X Euler angles: R = Rz(z) * Ry(y) * Rx(x), i.e. a rotation about Z first, then
// about the new Y, then about the newest X (the order of successive glRotate calls).
Eigen::Matrix3d rotation_from_euler_zyx(double z_rad, double y_rad, double x_rad);
// Inverse of rotation_from_euler_zyx; returns (z, y, x). For |y| = 90 deg (gimbal lock) x is 0.
Eigen::Vector3d euler_zyx_from_rotation(const Eigen::Matrix3d& r);

Eigen::Isometry3d make_isometry(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);

// Rotation angle (rad) of a_from_b^-1 * c_from_b style differences: the angle of R.
double rotation_angle(const Eigen::Matrix3d& r);

}  // namespace loupe
