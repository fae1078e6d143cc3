#include "alignment_components.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "mesh_builder.h"

namespace loupe::models {
namespace {

constexpr double kPi = std::numbers::pi;
const Eigen::Vector3f kSteel{0.62f, 0.63f, 0.66f};
const Eigen::Vector3f kBrass{0.72f, 0.60f, 0.36f};

double deg(double d) { return d * kPi / 180.0; }

Eigen::Vector2d rotate(const Eigen::Vector2d& p, double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  return {c * p.x() - s * p.y(), s * p.x() + c * p.y()};
}

Eigen::Vector2d polar(double r, double angle) { return {r * std::cos(angle), r * std::sin(angle)}; }

Datum point_datum(const std::string& name, const Eigen::Vector3d& p) {
  return Datum{name, Datum::Kind::kPoint, p, Eigen::Vector3d::Zero()};
}

// Appends arc points at radius r from angle a0 (exclusive) to a1 (exclusive), steps <= max_step,
// with the angles in `required` (inside the range) hit exactly.
void append_arc(std::vector<Eigen::Vector2d>& points, double r, double a0, double a1,
                double max_step, std::vector<double> required) {
  required.push_back(a1);
  double a = a0;
  for (double stop : required) {
    const int n = std::max(1, static_cast<int>(std::ceil((stop - a) / max_step - 1e-9)));
    for (int k = 1; k <= n; ++k) {
      const double t = a + (stop - a) * k / n;
      if (k < n || stop != a1) points.push_back(polar(r, t));
    }
    a = stop;
  }
}

}  // namespace

double AlignmentDims::lever_outer_distance() const {
  const double r = lever_circle_diameter / 2;
  return std::sqrt(r * r - lever_half_width() * lever_half_width());
}

Model make_component_a(const AlignmentDims& d) {
  const double rb = d.bore_diameter / 2;
  const double ro = d.outer_diameter / 2;
  const double gw = d.groove_half_width();
  const double gb = d.groove_bottom_distance();
  const double step = 2 * kPi / d.tube_segments;
  const double bore_edge = std::asin(gw / rb);  // half-angle of a groove's mouth on the bore
  const double gap_centre = deg(60);
  const double gap_inner = std::asin(d.gap_width / 2 / rb);
  const double gap_outer = std::asin(d.gap_width / 2 / ro);
  // Sync angles on both loops just outside the slot, so the caps zip by plain polar angle
  // elsewhere.
  const double sync_lo = gap_centre - (gap_inner + deg(5));
  const double sync_hi = gap_centre + (gap_inner + deg(5));

  // Inner loop (bore with three grooves), counter-clockwise, starting at groove 1's mouth edge.
  std::vector<Eigen::Vector2d> inner;
  std::size_t inner_sync[4] = {};  // sync_lo, slot corner lo, slot corner hi, sync_hi
  for (int r = 0; r < 3; ++r) {
    const double c = deg(120.0 * r);
    const double edge_x = std::sqrt(rb * rb - gw * gw);
    inner.push_back(rotate({edge_x, -gw}, c));
    inner.push_back(rotate({gb, -gw}, c));
    inner.push_back(rotate({gb, gw}, c));
    inner.push_back(rotate({edge_x, gw}, c));
    const double a0 = c + bore_edge;
    const double a1 = c + deg(120) - bore_edge;
    if (r == 0) {
      const double req[4] = {sync_lo, gap_centre - gap_inner, gap_centre + gap_inner, sync_hi};
      std::vector<double> required(req, req + 4);
      const std::size_t base = inner.size();
      append_arc(inner, rb, a0, a1, step, required);
      for (int k = 0; k < 4; ++k) {
        for (std::size_t i = base; i < inner.size(); ++i) {
          if (std::abs(std::atan2(inner[i].y(), inner[i].x()) - req[k]) < 1e-12) inner_sync[k] = i;
        }
      }
    } else {
      append_arc(inner, rb, a0, a1, step, {});
    }
  }
  // Outer loop, uniform in angle from 0 with the sync and slot corner angles inserted (uniform
  // samples closer than 0.5 deg to one are dropped).
  std::vector<Eigen::Vector2d> outer;
  std::size_t outer_sync[4] = {};
  {
    const double req[4] = {sync_lo, gap_centre - gap_outer, gap_centre + gap_outer, sync_hi};
    std::vector<std::pair<double, int>> angles;  // angle, required index or -1
    for (int k = 0; k < d.tube_segments; ++k) {
      const double a = k * step;
      bool near = false;
      for (double r : req) near = near || std::abs(r - a) < deg(0.5);
      if (!near) angles.emplace_back(a, -1);
    }
    for (int k = 0; k < 4; ++k) angles.emplace_back(req[k], k);
    std::sort(angles.begin(), angles.end());
    for (const auto& [a, k] : angles) {
      if (k >= 0) outer_sync[k] = outer.size();
      outer.push_back(polar(ro, a));
    }
  }

  Mesh mesh;
  const double zs = d.height - d.gap_depth;
  const Chain i0 = add_loop(mesh, inner, 0.0);
  const Chain is = add_loop(mesh, inner, zs);
  const Chain ih = add_loop(mesh, inner, d.height);
  const Chain o0 = add_loop(mesh, outer, 0.0);
  const Chain os = add_loop(mesh, outer, zs);
  const Chain oh = add_loop(mesh, outer, d.height);
  const auto in_slot = [](std::size_t k, const std::size_t sync[4]) {
    return k >= sync[1] && k < sync[2];
  };
  for (std::size_t k = 0; k < inner.size(); ++k) {
    add_wall_segment(mesh, i0, is, k, false);
    if (!in_slot(k, inner_sync)) add_wall_segment(mesh, is, ih, k, false);
  }
  for (std::size_t k = 0; k < outer.size(); ++k) {
    add_wall_segment(mesh, o0, os, k, true);
    if (!in_slot(k, outer_sync)) add_wall_segment(mesh, os, oh, k, true);
  }
  // Chains between consecutive sync points (the last one wraps around the loop).
  const auto chain = [](const Chain& loop, std::size_t from, std::size_t to) {
    Chain c;
    for (std::size_t k = from;; k = (k + 1) % loop.size()) {
      c.push_back(loop[k]);
      if (k == to && c.size() > 1) break;
    }
    return c;
  };
  for (int s = 0; s < 4; ++s) {
    const std::size_t ia = inner_sync[s];
    const std::size_t ib = inner_sync[(s + 1) % 4];
    const std::size_t oa = outer_sync[s];
    const std::size_t ob = outer_sync[(s + 1) % 4];
    zip_chains(mesh, chain(i0, ia, ib), chain(o0, oa, ob), false);
    if (s == 1) {
      zip_chains(mesh, chain(is, ia, ib), chain(os, oa, ob), true);  // slot floor
    } else {
      zip_chains(mesh, chain(ih, ia, ib), chain(oh, oa, ob), true);
    }
  }
  // Slot side walls (planes parallel to the slot's centre line).
  {
    const std::size_t a = inner_sync[1], oa = outer_sync[1];
    mesh.quad(is[a], ih[a], oh[oa], os[oa]);
    const std::size_t b = inner_sync[2], ob = outer_sync[2];
    mesh.quad(is[b], os[ob], oh[ob], ih[b]);
  }

  Model model;
  model.name = "component_a";
  model.parts.push_back(to_part("tube", mesh, kSteel));
  model.datums.push_back({"axis", Datum::Kind::kAxis, {0, 0, 0}, {0, 0, 1}});
  model.datums.push_back(point_datum("top_centre", {0, 0, d.height}));
  model.datums.push_back(point_datum("bottom_centre", {0, 0, 0}));
  for (int r = 0; r < 3; ++r) {
    // L_ar: the groove's bottom edge on the top face, from the clockwise corner to the other.
    const double c = deg(120.0 * r);
    const Eigen::Vector2d p = rotate({gb, -gw}, c);
    const Eigen::Vector2d q = rotate({gb, gw}, c);
    model.datums.push_back({"groove_" + std::to_string(r + 1),
                            Datum::Kind::kSegment,
                            {p.x(), p.y(), d.height},
                            {q.x(), q.y(), d.height}});
  }
  const Eigen::Vector2d gap = polar((rb + ro) / 2, gap_centre);
  model.datums.push_back(point_datum("gap_centre", {gap.x(), gap.y(), zs}));
  return model;
}

Model make_component_b(const AlignmentDims& d) {
  Mesh core;
  const double r_mid = (d.helix_diameter + d.helix_root_diameter) / 4;
  const double amp = (d.helix_diameter - d.helix_root_diameter) / 4;
  const int cols = d.helix_columns;
  const int rows = static_cast<int>(std::lround(d.height / d.helix_pitch * d.helix_rows_per_pitch));
  // Grid of rings at constant z; radius follows the ridge phase theta - 2 pi z / pitch.
  std::vector<Chain> ring(rows + 1);
  for (int j = 0; j <= rows; ++j) {
    const double z = d.height * j / rows;
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < cols; ++i) {
      const double a = 2 * kPi * i / cols;
      pts.push_back(polar(r_mid + amp * std::cos(a - 2 * kPi * z / d.helix_pitch), a));
    }
    ring[j] = add_loop(core, pts, z);
  }
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const int i1 = (i + 1) % cols;
      // Diagonal (i, j)-(i+1, j+1) runs closest to the ridge direction.
      core.triangle(ring[j][i], ring[j][i1], ring[j + 1][i1]);
      core.triangle(ring[j][i], ring[j + 1][i1], ring[j + 1][i]);
    }
  }
  add_cap(core, ring[0], {0, 0, 0}, false);
  add_cap(core, ring[rows], {0, 0, d.height}, true);

  // Levers: boxes radial from inside the core to the flat outer face P_r Q_r.
  const double lo = d.lever_outer_distance();
  const double hw = d.lever_half_width();
  Model model;
  model.name = "component_b";
  model.datums.push_back({"axis", Datum::Kind::kAxis, {0, 0, 0}, {0, 0, 1}});
  model.datums.push_back(point_datum("tip", {0, 0, 0}));
  model.datums.push_back(point_datum("top_centre", {0, 0, d.height}));
  for (int r = 0; r < 3; ++r) {
    const double c = deg(120.0 * r);
    const Eigen::Vector3d er(std::cos(c), std::sin(c), 0);
    const Eigen::Vector3d et(-std::sin(c), std::cos(c), 0);
    Eigen::Vector3d corners[8];
    for (int k = 0; k < 8; ++k) {
      corners[k] = ((k & 1) ? lo : d.lever_root_radius) * er + ((k & 2) ? hw : -hw) * et +
                   Eigen::Vector3d(0, 0, (k & 4) ? d.lever_length : 0.0);
    }
    add_hexahedron(core, corners);
    // Corners of the lever's top face seen by the top camera: P_r counter-clockwise of Q_r.
    const Eigen::Vector3d top(0, 0, d.lever_length);
    model.datums.push_back(point_datum("P" + std::to_string(r + 1), lo * er + hw * et + top));
    model.datums.push_back(point_datum("Q" + std::to_string(r + 1), lo * er - hw * et + top));
  }
  model.parts.insert(model.parts.begin(), to_part("body", core, kBrass));
  return model;
}

}  // namespace loupe::models
