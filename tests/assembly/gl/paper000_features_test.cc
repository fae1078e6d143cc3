// Paper 000's features and relative pose estimation on simulated-bench images (paper000 bench),
// against the truth: B's lines measured with B in place, then B moved out of view and C1
// refocused on A (paper 000, Fig. 10), A's lines and region R measured; the lines against those
// predicted from the true scene, the coarse orientation (eqs 7, 8) against the true relative
// orientation through the true J1, and the fine orientation's translation and epsilon rule.
#include "assembly/paper000_features.h"
#include "assembly/jacobian_calibration_run.h"
#include "assembly/prediction_shift.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>
#include <memory>

#include "calib/image_jacobians.h"
#include "core/units.h"
#include "hw/simulated_bench.h"
#include "render/egl_context.h"
#include "tracking/pose_estimation_000.h"

namespace loupe::assembly {
namespace {

std::filesystem::path bench_file() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return std::filesystem::path(dir != nullptr ? dir : ".") / "assets/benches/paper000.json";
}

GlContext& context() {
  static std::unique_ptr<EglContext> ctx = EglContext::create();
  return *ctx;
}

std::map<std::string, Line2d> by_name(const std::vector<PredictedLine>& lines) {
  std::map<std::string, Line2d> m;
  for (const auto& l : lines) m[l.name] = l.line;
  return m;
}

// Per-camera mean angle of the named lines relative to `base` (wrapped), from predictions.
Eigen::Vector3d angle_features(const std::map<std::string, Line2d>& base, const std::map<std::string, Line2d>& now) {
  return {mean_angle_change(base, now, {"L_b1", "L_p1", "L_q1", "L_b2", "L_p2", "L_q2", "L_b3", "L_p3", "L_q3"}, "C1"),
          mean_angle_change(base, now, {"L_2b4", "L_2b5"}, "C2"), mean_angle_change(base, now, {"L_3b4", "L_3b5"}, "C3")};
}

// The true J1 for B's lines: finite differences of their projection in the true cameras when B
// turns about the world axes (about B's own origin: angles do not depend on the pivot).
Eigen::Matrix3d true_j1_world_axes(const Scene& truth) {
  const auto base = by_name(predict_b_lines(truth));
  Eigen::Matrix3d j;
  const double d = deg_to_rad(0.01);
  for (int k = 0; k < 3; ++k) {
    Scene s = truth;
    SceneModel& b = s.model("B");
    const Eigen::Vector3d o = b.world_from_model.translation();
    b.world_from_model = Eigen::Translation3d(o) * Eigen::AngleAxisd(d, Eigen::Vector3d::Unit(k)) *
                         Eigen::Translation3d(-o) * b.world_from_model;
    j.col(k) = angle_features(base, by_name(predict_b_lines(s))) / d;
  }
  return j;
}

struct Measured {
  std::vector<MeasuredLine> lines;
  std::map<std::string, Line2d> found;
  cv::Mat c1;
};

// Searches the predictions of each camera shifted by that camera's shift, which the first call
// (shifts empty) finds from the predictions themselves (prediction_shift.h).
Measured measure_all(hw::SimulatedBench& bench, const std::vector<PredictedLine>& predicted,
                     std::map<std::string, Eigen::Vector2d>& shifts) {
  Measured m;
  for (const std::string cam : {"C1", "C2", "C3"}) {
    const cv::Mat image = bench.camera(cam).grab().image;
    if (cam == "C1") m.c1 = image;
    if (!shifts.count(cam)) {
      const PredictionShift shift = find_prediction_shift(image, lines_of_camera(predicted, cam));
      EXPECT_TRUE(shift.ok()) << shift.failure;
      std::cout << cam << ": B found " << shift.shift_px.transpose() << " px from its nominal place, "
                << shift.lines_agreeing << " of " << shift.lines_searched << " lines agree\n";
      shifts[cam] = shift.shift_px;
    }
    for (const auto& l : measure_lines(image, shift_predictions(lines_of_camera(predicted, cam), shifts.at(cam)))) {
      m.lines.push_back(l);
      if (l.found) m.found[l.predicted.name] = l.found->line;
    }
  }
  return m;
}

// Distance between a measured and a true line: the larger distance of the true segment's ends
// from the measured line (px), and their angle difference (deg).
std::pair<double, double> line_error(const Line2d& measured, const PredictedLine& truth) {
  const double d = std::max(std::abs(measured.signed_distance(truth.p1)), std::abs(measured.signed_distance(truth.p2)));
  return {d, rad_to_deg(std::abs(calib::wrap_line_angle(measured.angle() - truth.line.angle())))};
}

TEST(Paper000Features, LinesAndRelativePoseOnTheSimulatedBench) {
  const hw::BenchConfig config = hw::load_bench_config(bench_file());
  hw::SimulatedBench bench(config, &context());

  // 1. B in place: its lines in C1, C2, C3.
  const Scene truth_b = bench.world().true_scene();
  std::map<std::string, Eigen::Vector2d> shifts;
  const Measured b = measure_all(bench, predict_b_lines(nominal_scene_after(config, {})), shifts);
  const auto true_b = predict_b_lines(truth_b);
  // Lever 1 (along +X) lies on A's equally lit top face in C1 and may be lost: every miss is
  // printed with the extractor's reason, and at most that lever's three lines may be missing.
  int misses = 0;
  for (const auto& m : b.lines) {
    if (!m.found) std::cout << "not found: " << m.failure << "\n", ++misses;
  }
  EXPECT_LE(misses, 3);
  for (const auto& t : true_b) {
    const auto it = b.found.find(t.name);
    if (it == b.found.end()) continue;
    // B's tip line is the bottom of whichever lever is outermost, which B's tilt puts a few px
    // off the line through the two outer corners that stands for it here; the Jacobian run's
    // test checks it through the motions it measures.
    if (t.name.find("_tip") != std::string::npos) continue;
    const auto [d, a] = line_error(it->second, t);
    std::cout << "B " << t.name << ": " << d << " px, " << a << " deg\n";
    // The right edge, not its neighbour: the nearest wrong ones lie 20 px and more away (the
    // helix core's end below B's tip: 22-27 px). The precision is printed above, not bounded.
    EXPECT_LT(d, 4.0) << t.name;
    EXPECT_LT(a, 0.4) << t.name;
  }

  // 2. B out of view (+5 mm along X), C1 refocused 4.5 mm down onto A's top face.
  bench.motion().move_by("mx", 5.0);
  bench.motion().move_by("f1", 4.5);
  bench.settle();
  ASSERT_FALSE(bench.motion().fault().has_value());
  const std::map<std::string, double> travel = {{"mx", 5.0}, {"f1", 4.5}};
  const Scene truth_a = bench.world().true_scene();
  const Measured a = measure_all(bench, predict_a_lines(nominal_scene_after(config, travel)), shifts);
  const auto true_a = predict_a_lines(truth_a);
  for (const auto& t : true_a) {
    const auto it = a.found.find(t.name);
    ASSERT_TRUE(it != a.found.end()) << t.name << " not found";
    const auto [d, ang] = line_error(it->second, t);
    std::cout << "A " << t.name << ": " << d << " px, " << ang << " deg\n";
    EXPECT_LT(d, 4.0) << t.name;
    EXPECT_LT(ang, 0.4) << t.name;
  }

  // 3. Coarse orientation (eqs 7, 8) against the truth: the image errors against those of the
  // true lines, and inv(J1) of them against B's true orientation relative to A.
  tracking::CoarseOrientationLines co_lines;
  std::vector<int> levers_found;
  for (int r = 1; r <= 3; ++r) {
    const std::string s = std::to_string(r);
    if (b.found.count("L_b" + s) && b.found.count("L_p" + s) && b.found.count("L_q" + s)) levers_found.push_back(r);
    if (!b.found.count("L_b" + s)) continue;
    co_lines.c1_b.push_back(b.found.at("L_b" + s));
    co_lines.c1_a.push_back(a.found.at("L_a" + s));
  }
  ASSERT_GE(levers_found.size(), 2u);
  co_lines.c2_b = {b.found.at("L_2b4"), b.found.at("L_2b5")};
  co_lines.c2_a = {a.found.at("L_2a4"), a.found.at("L_2a5")};
  co_lines.c3_b = {b.found.at("L_3b4"), b.found.at("L_3b5")};
  co_lines.c3_a = {a.found.at("L_3a4"), a.found.at("L_3a5")};
  const Eigen::Matrix3d j1 = true_j1_world_axes(truth_b);
  const tracking::CoarseOrientation co = tracking::coarse_orientation(co_lines, j1);
  const Eigen::Matrix3d b_from_a = truth_b.model("B").world_from_model.linear() *
                                   truth_a.model("A").world_from_model.linear().transpose();
  const Eigen::AngleAxisd rel(b_from_a);
  const Eigen::Vector3d true_rotation = rel.angle() * rel.axis();
  std::cout << "J1 (true, world axes):\n" << j1 << "\ncoarse image errors (deg): "
            << (co.image_error_rad * 180 / kPi).transpose() << "\ninv(J1) (deg): "
            << (co.rotation_rad * 180 / kPi).transpose() << "\ntrue B relative to A (deg): "
            << (true_rotation * 180 / kPi).transpose() << "\n";
  // Eq (7) averages lever faces against groove bottoms, whose truth differs by the parts'
  // deviations; paper 000 gives its coarse orientation a precision of 0.1 deg.
  EXPECT_LT((co.rotation_rad - true_rotation).cwiseAbs().maxCoeff(), deg_to_rad(0.1));

  // 4. Fine orientation (eqs 9-12): B turned 1.5 deg counter-clockwise (seen from +Z) against A
  // puts every P_r (the counter-clockwise corners) into a groove wall: eq (12) says +eps.
  std::vector<tracking::LeverLines> levers;
  std::vector<Line2d> grooves;
  for (int r : levers_found) {
    const std::string s = std::to_string(r);
    levers.push_back({b.found.at("L_b" + s), b.found.at("L_p" + s), b.found.at("L_q" + s)});
    grooves.push_back(a.found.at("L_a" + s));
  }
  const PredictedCircle contour = predict_a_contour(nominal_scene_after(config, travel));
  const int half = static_cast<int>(contour.radius_px * 1.15);
  const cv::Rect roi = cv::Rect(static_cast<int>(contour.centre.x()) - half, static_cast<int>(contour.centre.y()) - half,
                                2 * half, 2 * half) &
                       cv::Rect(0, 0, a.c1.cols, a.c1.rows);
  const cv::Mat region = tracking::otsu_region(a.c1, roi);
  const auto corners = tracking::lever_corners(levers);
  const tracking::FineOrientation fine = tracking::fine_orientation(corners, grooves, region);
  // The truth: the same translation computed from the true lines.
  std::vector<tracking::LeverLines> true_levers;
  std::vector<Line2d> true_grooves;
  const auto tb = by_name(true_b);
  const auto ta = by_name(true_a);
  for (int r : levers_found) {
    const std::string s = std::to_string(r);
    true_levers.push_back({tb.at("L_b" + s), tb.at("L_p" + s), tb.at("L_q" + s)});
    true_grooves.push_back(ta.at("L_a" + s));
  }
  const Eigen::Vector2d true_t = tracking::corner_translation(tracking::lever_corners(true_levers), true_grooves,
                                                               tracking::FineObjective::kLeastSquares);
  std::cout << "fine translation " << fine.translation.transpose() << " px (truth " << true_t.transpose()
            << "), delta " << rad_to_deg(fine.delta_theta_c1_rad) << " deg, levers used " << levers.size() << "\n";
  EXPECT_LT((fine.translation - true_t).norm(), 0.5);
  // B stands 1.4 deg about Z off A here: each lever's P corner, which the turn pushes into A's
  // wall, lies in R. Q lies inside the groove, 10 um (4 px) of clearance less 3 px of the turn
  // from its bottom line: within 2.5 px of the line, the 2 px inset of the test puts it on R's
  // edge, so it may go either way; farther from the line it must lie outside R. The epsilon rule
  // then follows from the corners found (eq 12).
  bool any_q = false;
  for (std::size_t i = 0; i < levers.size(); ++i) {
    const double q_from_line = std::abs(grooves[i].signed_distance(fine.translated[i].q));
    std::cout << "lever " << levers_found[i] << ": P " << grooves[i].signed_distance(fine.translated[i].p) << " px, Q "
              << grooves[i].signed_distance(fine.translated[i].q) << " px from L_a (translated); in R: "
              << fine.p_in_region[i] << ", " << fine.q_in_region[i] << "\n";
    EXPECT_TRUE(fine.p_in_region[i]) << i;
    if (q_from_line > 2.5) {
      EXPECT_FALSE(fine.q_in_region[i]) << i;
    }
    any_q = any_q || fine.q_in_region[i];
  }
  EXPECT_EQ(fine.delta_theta_c1_rad, any_q ? 0.0 : deg_to_rad(0.03));
  EXPECT_EQ(fine.both_in_region, any_q);
  // A's centre from its groove lines against the true top centre.
  const Eigen::Vector2d centre = tracking::centre_of_lines({a.found.at("L_a1"), a.found.at("L_a2"), a.found.at("L_a3")});
  const SceneModel& true_a_model = truth_a.model("A");
  const Eigen::Vector2d true_centre = truth_a.camera("C1").project(
      true_a_model.world_from_model * true_a_model.model->datum("top_centre").point);
  std::cout << "A's centre from its grooves: " << (centre - true_centre).norm() << " px from the truth\n";
  EXPECT_LT((centre - true_centre).norm(), 1.0);
}

}  // namespace
}  // namespace loupe::assembly
