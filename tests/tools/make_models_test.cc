// Geometry of the generated CAD models (dimensions from the papers, datums, closed meshes) and
// the committed assets/models/*.glb being exactly what the generator writes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <unistd.h>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <set>
#include <tuple>

#include "make_models/alignment_components.h"
#include "make_models/chessboard.h"
#include "make_models/microgripper.h"
#include "make_models/model_catalog.h"
#include "make_models/peg_in_hole_parts.h"
#include "render/model_io.h"

namespace loupe::models {
namespace {

using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

// Welds vertices split by compute_normals back together by exact position.
std::vector<std::uint32_t> welded_indices(const Part& part) {
  std::map<std::tuple<float, float, float>, std::uint32_t> ids;
  std::vector<std::uint32_t> id_of(part.positions.size());
  for (std::size_t i = 0; i < part.positions.size(); ++i) {
    const auto& p = part.positions[i];
    id_of[i] =
        ids.emplace(std::make_tuple(p.x(), p.y(), p.z()), static_cast<std::uint32_t>(ids.size()))
            .first->second;
  }
  std::vector<std::uint32_t> out;
  for (auto i : part.indices) out.push_back(id_of[i]);
  return out;
}

// strict: every edge borders exactly two triangles, traversed in opposite directions (a closed,
// consistently oriented 2-manifold). Otherwise: each edge is traversed as often one way as the
// other (a union of closed shells that may share edges).
::testing::AssertionResult is_closed(const Part& part, bool strict) {
  const auto idx = welded_indices(part);
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (std::size_t t = 0; t + 2 < idx.size(); t += 3) {
    for (int k = 0; k < 3; ++k) {
      const auto a = idx[t + k];
      const auto b = idx[t + (k + 1) % 3];
      if (a == b) return ::testing::AssertionFailure() << part.name << ": degenerate triangle";
      ++directed[{a, b}];
    }
  }
  for (const auto& [edge, count] : directed) {
    const auto it = directed.find({edge.second, edge.first});
    const int back = it == directed.end() ? 0 : it->second;
    if (back != count || (strict && count != 1)) {
      return ::testing::AssertionFailure()
             << part.name << ": edge " << edge.first << "-" << edge.second << " used " << count
             << " times, the other way " << back;
    }
  }
  return ::testing::AssertionSuccess();
}

double signed_volume(const Part& part) {
  double v = 0;
  for (std::size_t t = 0; t < part.indices.size(); t += 3) {
    const Vector3d a = part.positions[part.indices[t]].cast<double>();
    const Vector3d b = part.positions[part.indices[t + 1]].cast<double>();
    const Vector3d c = part.positions[part.indices[t + 2]].cast<double>();
    v += a.dot(b.cross(c)) / 6;
  }
  return v;
}

// Normals agree with the winding (counter-clockwise from outside).
void expect_normals_follow_winding(const Part& part) {
  int bad = 0;
  for (std::size_t t = 0; t < part.indices.size(); t += 3) {
    const auto& a = part.positions[part.indices[t]];
    const auto& b = part.positions[part.indices[t + 1]];
    const auto& c = part.positions[part.indices[t + 2]];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    if (n.norm() == 0) continue;
    for (int k = 0; k < 3; ++k) {
      if (part.normals[part.indices[t + k]].dot(n.normalized()) < 0.3f) ++bad;
    }
  }
  EXPECT_EQ(bad, 0) << part.name;
}

void expect_point(const Model& m, const std::string& name, const Vector3d& p, double tol = 1e-9) {
  const Datum& d = m.datum(name);
  EXPECT_EQ(d.kind, Datum::Kind::kPoint) << name;
  EXPECT_LT((d.point - p).norm(), tol) << name << " = " << d.point.transpose();
}

void expect_axis(const Model& m, const std::string& name, const Vector3d& origin,
                 const Vector3d& dir) {
  const Datum& d = m.datum(name);
  EXPECT_EQ(d.kind, Datum::Kind::kAxis) << name;
  EXPECT_LT((d.point - origin).norm(), 1e-9) << name;
  EXPECT_LT((d.other - dir).norm(), 1e-9) << name;
}

void expect_common(const Model& m) {
  EXPECT_NO_THROW(m.validate());
  EXPECT_LT(m.triangle_count(), 150000u);
  for (const auto& part : m.parts) {
    EXPECT_GT(part.triangle_count(), 0u);
    expect_normals_follow_winding(part);
  }
}

// Radii (about the Z axis) of a part's vertices whose z lies in [z0, z1].
std::pair<double, double> radius_range(const Part& part, double z0, double z1) {
  double lo = 1e9, hi = 0;
  for (const auto& p : part.positions) {
    if (p.z() < z0 || p.z() > z1) continue;
    const double r = std::hypot(p.x(), p.y());
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  return {lo, hi};
}

// Area of the part of a disc of this radius with x > 0 and |y| < half_width.
double half_strip_area(double radius, double half_width) {
  return half_width * std::sqrt(radius * radius - half_width * half_width) +
         radius * radius * std::asin(half_width / radius);
}

TEST(MakeModels, ComponentBLeversFromThePaper) {
  const AlignmentDims dims;
  const Model b = make_component_b(dims);
  expect_common(b);
  ASSERT_EQ(b.parts.size(), 1u);
  EXPECT_TRUE(is_closed(b.parts[0], false));
  EXPECT_GT(signed_volume(b.parts[0]), 0);
  const AlignedBox box = b.bounds();
  EXPECT_NEAR(box.min.z(), 0.0, 1e-6);
  EXPECT_NEAR(box.max.z(), 30.0, 1e-5);
  for (int r = 1; r <= 3; ++r) {
    const Vector3d p = b.datum("P" + std::to_string(r)).point;
    const Vector3d q = b.datum("Q" + std::to_string(r)).point;
    EXPECT_NEAR(std::hypot(p.x(), p.y()), 1.5, 1e-12);  // circle of diameter 3.0 mm
    EXPECT_NEAR(std::hypot(q.x(), q.y()), 1.5, 1e-12);
    EXPECT_NEAR((p - q).norm(), 0.6, 1e-12);  // chord P_r Q_r
    // Lever r is centred at (r - 1) * 120 deg, P counter-clockwise of Q.
    const Vector3d mid = (p + q) / 2;
    EXPECT_NEAR(std::atan2(mid.y(), mid.x()), std::remainder((r - 1) * 2 * kPi / 3, 2 * kPi),
                1e-12);
    EXPECT_GT(q.cross(p).z(), 0);
    EXPECT_NEAR(p.z(), dims.lever_length, 1e-12);
  }
  // The helix: crest diameter 1.0 mm, a ridge (not a plain cylinder) above the levers.
  const auto [lo, hi] = radius_range(b.parts[0], dims.lever_length + 0.1, 29.9);
  EXPECT_NEAR(hi, 0.5, 1e-5);
  EXPECT_NEAR(lo, 0.4, 1e-5);
  // Nothing sticks out past the lever corner circle.
  const auto [lo_all, hi_all] = radius_range(b.parts[0], -1, 31);
  EXPECT_LE(hi_all, 1.5 + 1e-6);
  (void)lo_all;
  expect_axis(b, "axis", {0, 0, 0}, {0, 0, 1});
  expect_point(b, "tip", {0, 0, 0});
}

TEST(MakeModels, ComponentAGroovesFitTheLeversWithTenMicrons) {
  const AlignmentDims dims;
  const Model a = make_component_a(dims);
  const Model b = make_component_b(dims);
  expect_common(a);
  ASSERT_EQ(a.parts.size(), 1u);
  EXPECT_TRUE(is_closed(a.parts[0], true));
  const AlignedBox box = a.bounds();
  EXPECT_NEAR(box.max.z() - box.min.z(), 30.0, 1e-5);
  EXPECT_NEAR(box.max.x(), dims.outer_diameter / 2, 1e-6);
  for (int r = 1; r <= 3; ++r) {
    const Datum& g = a.datum("groove_" + std::to_string(r));
    ASSERT_EQ(g.kind, Datum::Kind::kSegment);
    const Vector3d p = b.datum("P" + std::to_string(r)).point;
    const Vector3d q = b.datum("Q" + std::to_string(r)).point;
    // Groove bottom L_ar is parallel to the lever face P_r Q_r and 10 um beyond it.
    Vector3d n = (p + q) / 2;
    n.z() = 0;
    n.normalize();
    EXPECT_NEAR(g.point.dot(n) - p.dot(n), 0.010, 1e-9);
    EXPECT_NEAR(g.other.dot(n) - p.dot(n), 0.010, 1e-9);
    // Groove width = lever width + 2 x 10 um.
    EXPECT_NEAR((g.other - g.point).norm() - (p - q).norm(), 0.020, 1e-9);
    EXPECT_NEAR(g.point.z(), 30.0, 1e-12);
  }
  // Volume: annulus minus three grooves minus the slot at the top.
  const double rb = dims.bore_diameter / 2, ro = dims.outer_diameter / 2;
  const double gw = dims.groove_half_width(), gb = dims.groove_bottom_distance();
  const double groove = 2 * gw * gb - half_strip_area(rb, gw);
  const double hs = dims.gap_width / 2;
  const double slot = half_strip_area(ro, hs) - half_strip_area(rb, hs);
  const double expected = 30.0 * (kPi * (ro * ro - rb * rb) - 3 * groove) - dims.gap_depth * slot;
  EXPECT_NEAR(signed_volume(a.parts[0]), expected, 1e-3 * expected);
  // The gap sits midway between grooves 1 and 2 and is cut down from the top.
  const Vector3d gap = a.datum("gap_centre").point;
  EXPECT_NEAR(std::atan2(gap.y(), gap.x()), kPi / 3, 1e-12);
  EXPECT_NEAR(gap.z(), 30.0 - dims.gap_depth, 1e-12);
  expect_axis(a, "axis", {0, 0, 0}, {0, 0, 1});
  expect_point(a, "top_centre", {0, 0, 30});
}

TEST(MakeModels, MatingRodHoleAlongY) {
  const PegInHoleDims dims;
  const Model rod = make_mating_rod(dims);
  expect_common(rod);
  ASSERT_EQ(rod.parts.size(), 1u);
  EXPECT_TRUE(is_closed(rod.parts[0], true));
  const double ro = dims.rod_diameter / 2, rh = dims.hole_diameter / 2;
  const double n = dims.rod_segments, m = dims.hole_segments;
  const double expected = dims.rod_length * n / 2 * ro * ro * std::sin(2 * kPi / n) -
                          dims.hole_depth * m / 2 * rh * rh * std::sin(2 * kPi / m);
  EXPECT_NEAR(signed_volume(rod.parts[0]), expected, 1e-5 * expected);
  // Vertices of the hole wall lie on the 100 um circle about the Y axis, chord error < 0.5 um.
  int on_hole = 0;
  for (const auto& p : rod.parts[0].positions) {
    const double r = std::hypot(p.x(), p.z());
    if (std::abs(r - rh) < 1e-6) ++on_hole;
  }
  EXPECT_GT(on_hole, 0);
  EXPECT_LT(rh * (1 - std::cos(kPi / m)), 0.5e-3);
  const AlignedBox box = rod.bounds();
  EXPECT_NEAR(box.min.y(), 0.0, 1e-6);
  EXPECT_NEAR(box.max.y(), dims.rod_length, 1e-5);
  EXPECT_NEAR(box.max.x(), ro, 1e-6);
  expect_point(rod, "hole_centre", {0, 0, 0});
  expect_axis(rod, "hole_axis", {0, 0, 0}, {0, 1, 0});
  expect_point(rod, "edge_point_1", {-ro, 0, 0});
  expect_point(rod, "edge_point_2", {ro, 0, 0});
}

TEST(MakeModels, SupportBlockCarriesTheRod) {
  const PegInHoleDims dims;
  const Model block = make_support_block(dims);
  expect_common(block);
  EXPECT_TRUE(is_closed(block.parts[0], true));
  const AlignedBox box = block.bounds();
  EXPECT_NEAR(box.max.z(), -dims.rod_diameter / 2, 1e-6);  // the rod rests on the top face
  for (int k = 1; k <= 6; ++k) {
    const Vector3d c = block.datum("corner_" + std::to_string(k)).point;
    // Each corner is a corner of the box.
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(std::abs(c[i] - box.min[i]) < 1e-6 || std::abs(c[i] - box.max[i]) < 1e-6);
    }
    // Visible to a camera looking along (0, 1, -1): on the top face or the front (-Y) face.
    EXPECT_TRUE(std::abs(c.z() - box.max.z()) < 1e-6 || std::abs(c.y() - box.min.y()) < 1e-6);
  }
  EXPECT_GT(box.min.y(), 0.0);  // the rod's end face with the hole overhangs the block
}

TEST(MakeModels, Micropeg) {
  const PegInHoleDims dims;
  const Model peg = make_micropeg(dims);
  expect_common(peg);
  EXPECT_TRUE(is_closed(peg.parts[0], true));
  const AlignedBox box = peg.bounds();
  EXPECT_NEAR(box.max.x() - box.min.x(), 0.080, 1e-6);
  EXPECT_NEAR(box.max.y() - box.min.y(), 1.2, 1e-6);
  EXPECT_NEAR(box.max.y(), 0.0, 1e-7);
  expect_point(peg, "tip", {0, 0, 0});
  expect_axis(peg, "axis", {0, 0, 0}, {0, 1, 0});
  EXPECT_GT(signed_volume(peg.parts[0]), 0);
}

TEST(MakeModels, MicrogripperMarkerGivesThePapersTip) {
  const Model g = make_microgripper();
  expect_common(g);
  for (const auto& part : g.parts) {
    EXPECT_TRUE(is_closed(part, false)) << part.name;
    EXPECT_GT(signed_volume(part), 0) << part.name;
  }
  const Vector3d t1 = g.datum("T1").point, t3 = g.datum("T3").point;
  const Vector3d tp = g.datum("T_prime").point;
  EXPECT_LT((tp - (t1 + t3) / 2).norm(), 1e-12);
  // Paper 002, Section VI.A(3): T' = (0.903677, -26.33871, -1.136224) mm with r = 1.0 mm and
  // delta = 3.6 mm gives the tip (0.903677, -22.73871, -0.136224) mm; the model frame is parallel
  // to the world there, so world_from_gripper is a translation.
  const Vector3d world_tp(0.903677, -26.33871, -1.136224);
  const Vector3d world_from_model = world_tp - tp;
  EXPECT_LT(
      (world_from_model + g.datum("tip").point - Vector3d(0.903677, -22.73871, -0.136224)).norm(),
      1e-9);
  expect_point(g, "tip", {0, 0, 0});
  expect_axis(g, "axis", {0, 0, 0}, {0, 1, 0});
  // The plate's upper face touches the sleeve (radius r below the axis).
  EXPECT_NEAR(tp.z(), -1.0, 1e-12);
  double sleeve_radius = 0;  // about the gripper axis (Y)
  for (const auto& p : g.find_part("sleeve")->positions) {
    sleeve_radius = std::max(sleeve_radius, std::hypot(double(p.x()), double(p.z())));
  }
  EXPECT_NEAR(sleeve_radius, 1.0, 1e-6);
}

TEST(MakeModels, Chessboard) {
  const Model board = make_chessboard();
  expect_common(board);
  ASSERT_NE(board.find_part("black"), nullptr);
  ASSERT_NE(board.find_part("white"), nullptr);
  const AlignedBox box = board.bounds();
  EXPECT_NEAR(box.max.x() - box.min.x(), 17.0, 1e-6);
  EXPECT_NEAR(box.max.y() - box.min.y(), 10.0, 1e-6);
  EXPECT_NEAR(box.max.z(), 0.0, 1e-7);
  for (const auto& part : board.parts) {
    EXPECT_TRUE(is_closed(part, false)) << part.name;
    EXPECT_NEAR(signed_volume(part), 85 * 0.5, 1e-4) << part.name;  // 85 squares each
  }
  expect_point(board, "origin", {0, 0, 0});
  expect_point(board, "inner_corner_origin", {1, 1, 0});
  EXPECT_LT(board.find_part("black")->positions[0].x(), 1.0);  // the square at the origin is black
}

std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::filesystem::path env_path(const char* name) {
  const char* value = std::getenv(name);
  return value == nullptr ? std::filesystem::path() : std::filesystem::path(value);
}

TEST(MakeModels, CommittedAssetsAreWhatTheGeneratorWrites) {
  const auto source = env_path("LOUPE_SOURCE_DIR");
  ASSERT_FALSE(source.empty()) << "set LOUPE_SOURCE_DIR to the repository";
  // The build tree's generator: through LOUPE_BINARY_DIR when set, else the path CMake compiled in.
  const auto binary = env_path("LOUPE_BINARY_DIR");
  const std::filesystem::path generator =
      binary.empty() ? std::filesystem::path(LOUPE_MAKE_MODELS_EXE)
                     : binary / "tools/make_models/loupe_make_models";
  ASSERT_TRUE(std::filesystem::exists(generator)) << generator;
  const auto out = std::filesystem::temp_directory_path() /
                   ("loupe_make_models_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  const std::string cmd = "\"" + generator.string() + "\" --out \"" + out.string() + "\" > \"" +
                          (out.string() + ".log") + "\"";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::set<std::string> written;
  for (const auto& entry : model_catalog()) {
    const auto file = out / (entry.name + ".glb");
    const auto committed = source / "assets/models" / (entry.name + ".glb");
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    EXPECT_LT(std::filesystem::file_size(file), 5u << 20) << file;
    EXPECT_TRUE(read_file(file) == read_file(committed))
        << committed << " differs from the generator's output: rerun loupe_make_models --out "
        << (source / "assets/models");
    // Round trip through the loader: same triangles and datums.
    const Model built = entry.build();
    const Model loaded = load_model(file);
    EXPECT_EQ(loaded.triangle_count(), built.triangle_count()) << entry.name;
    ASSERT_EQ(loaded.datums.size(), built.datums.size()) << entry.name;
    for (const auto& d : built.datums) {
      const Datum& l = loaded.datum(d.name);
      EXPECT_EQ(l.kind, d.kind) << entry.name << "/" << d.name;
      EXPECT_LT((l.point - d.point).norm(), 1e-9) << entry.name << "/" << d.name;
      if (d.kind != Datum::Kind::kPoint) {
        EXPECT_LT((l.other - d.other).norm(), 1e-9) << entry.name << "/" << d.name;
      }
    }
    written.insert(entry.name + ".glb");
  }
  for (const auto& f : std::filesystem::directory_iterator(source / "assets/models")) {
    if (f.path().extension() == ".glb") {
      EXPECT_TRUE(written.count(f.path().filename().string())) << "stale asset " << f.path();
    }
  }
  std::filesystem::remove_all(out);
  std::filesystem::remove(out.string() + ".log");
}

}  // namespace
}  // namespace loupe::models
