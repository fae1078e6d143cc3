#pragma once
// Image lines A u + B v + C = 0 (paper 000, eq 6), in OpenCV pixel coordinates (u right, v down).
//
// A Line2d is oriented: its direction is (B, -A) and its unit normal (A, B) points to the right
// of that direction as seen on the screen (v down). (A, B, C) and (-A, -B, -C) are the same set
// of points but opposite orientations; angle() and signed_distance() depend on the orientation.
#include <Eigen/Core>
#include <optional>
#include <vector>

namespace loupe {

struct Line2d {
  double a = 0.0, b = 1.0, c = 0.0;  // a^2 + b^2 = 1

  // Scales (a, b, c) so that a^2 + b^2 = 1 (keeping the orientation); throws loupe::Error if
  // a = b = 0 or a coefficient is not finite.
  static Line2d from_coefficients(double a, double b, double c);
  // The line through p and q, directed from p to q. Throws loupe::Error if p == q.
  static Line2d through_points(const Eigen::Vector2d& p, const Eigen::Vector2d& q);
  // Total least squares (orthogonal regression): minimises sum w_i d_i^2 over all lines.
  // Weights are optional (empty = all 1; else one finite weight >= 0 per point). The result is
  // oriented with angle() in (-pi/2, pi/2]. Throws loupe::Error for fewer than 2 points (with
  // positive weight), mismatched or invalid weights, coincident points, or an isotropic scatter
  // (no preferred direction).
  static Line2d fit_total_least_squares(const std::vector<Eigen::Vector2d>& points,
                                        const std::vector<double>& weights = {});

  Eigen::Vector2d normal() const { return {a, b}; }
  Eigen::Vector2d direction() const { return {b, -a}; }
  // atan2(-A, B) (paper 000, eqs 7-8): the angle of direction() from the +u axis, in (-pi, pi],
  // positive towards +v (clockwise on the screen).
  double angle() const;
  // A u + B v + C: positive on the side normal() points to.
  double signed_distance(const Eigen::Vector2d& p) const;
  // The foot of the perpendicular from p.
  Eigen::Vector2d project(const Eigen::Vector2d& p) const;
  // The same points with the opposite orientation.
  Line2d flipped() const { return {-a, -b, -c}; }
};

// Intersection of two lines (the correct form of paper 000, eq 9, which is garbled):
//   u = (B1 C2 - B2 C1) / (A1 B2 - A2 B1),  v = (A2 C1 - A1 C2) / (A1 B2 - A2 B1).
// nullopt when |A1 B2 - A2 B1| (the sine of the angle between them) is <= parallel_tolerance.
std::optional<Eigen::Vector2d> intersection(const Line2d& l1, const Line2d& l2,
                                            double parallel_tolerance = 1e-12);

// Paper 000, eq (13): image coordinates of camera 1, {I_1}, to the frame {I_1Ci} whose first
// axis is the view direction V'_i = (du, dv) of side camera i in camera 1's image:
//   [u_bar; v_bar] = [du dv; -dv du] [u; v],
// i.e. u_bar is the coordinate along V'_i (depth as seen from camera i) and v_bar the coordinate
// across it, which picks the left-/right-most points (largest/smallest v_bar). The direction is
// normalised first (the paper's V'_i is unit, eq 18), so this is a pure rotation by
// -atan2(dv, du). Throws loupe::Error for a zero or non-finite direction.
Eigen::Matrix2d view_frame_rotation(const Eigen::Vector2d& view_direction);
Eigen::Vector2d view_frame_from_image(const Eigen::Vector2d& view_direction,
                                      const Eigen::Vector2d& uv);
// Inverse of view_frame_from_image.
Eigen::Vector2d image_from_view_frame(const Eigen::Vector2d& view_direction,
                                      const Eigen::Vector2d& uv_bar);

}  // namespace loupe
