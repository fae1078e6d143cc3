// The pose with the intrinsics held, from line pairs: recovers a known pose from a start 0.2 deg
// and 50 um off when the prior is loose, stays at the start when the prior is tight, and refuses
// bad input.
#include "calib/pose_from_lines.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/units.h"

namespace loupe::calib {
namespace {

struct Bench {
  PinholeIntrinsics k;
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  LinePairSet pairs;
};

// A box's 9 edges seen from 60 mm at 3 um/px; the image endpoints are where the true camera
// images points a third and two thirds along each edge.
Bench make_bench() {
  Bench b;
  b.k.fx = b.k.fy = 20000.0;
  b.k.cx = 1224.0;
  b.k.cy = 1025.0;
  b.truth.linear() = (Eigen::AngleAxisd(deg_to_rad(40.0), Eigen::Vector3d::UnitX()) *
                      Eigen::AngleAxisd(deg_to_rad(5.0), Eigen::Vector3d::UnitY())).toRotationMatrix();
  b.truth.translation() = Eigen::Vector3d(0.1, -0.2, 60.0);
  const double s = 1.5;
  const std::vector<std::array<Eigen::Vector3d, 2>> edges = {
      {{{-s, -s, 0}, {s, -s, 0}}}, {{{-s, s, 0}, {s, s, 0}}}, {{{-s, -s, 0}, {-s, s, 0}}},
      {{{s, -s, 0}, {s, s, 0}}},   {{{-s, -s, 0}, {-s, -s, s}}}, {{{s, -s, 0}, {s, -s, s}}},
      {{{-s, -s, s}, {s, -s, s}}}, {{{s, s, 0}, {s, s, s}}},   {{{-s, s, 0}, {-s, s, s}}}};
  for (const auto& e : edges) {
    LinePair p;
    p.model = e;
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector3d x = b.truth * (e[0] + (i + 1) / 3.0 * (e[1] - e[0]));
      p.image[i] = Eigen::Vector2d(b.k.fx * x.x() / x.z() + b.k.cx, b.k.fy * x.y() / x.z() + b.k.cy);
    }
    b.pairs.pairs.push_back(p);
  }
  return b;
}

Eigen::Isometry3d offset_start(const Eigen::Isometry3d& truth) {
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.linear() = Eigen::AngleAxisd(deg_to_rad(0.2), Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  d.translation() = Eigen::Vector3d(0.03, -0.04, 0.02);
  return d * truth;
}

TEST(PoseFromLines, RecoversTheTruePoseWithALoosePrior) {
  const Bench b = make_bench();
  const PoseFromLinesResult r = refine_pose_from_lines(b.pairs, b.k, offset_start(b.truth), 1.0, 100.0);
  EXPECT_LT(r.rms_px, 1e-3);
  EXPECT_LT((r.cam_from_world.translation() - b.truth.translation()).norm(), 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(r.cam_from_world.linear() * b.truth.linear().transpose()).angle(), 1e-6);
  ASSERT_EQ(r.h_px.size(), b.pairs.pairs.size());
}

TEST(PoseFromLines, ATightPriorHoldsThePoseNearTheStart) {
  const Bench b = make_bench();
  const Eigen::Isometry3d start = offset_start(b.truth);
  const PoseFromLinesResult r = refine_pose_from_lines(b.pairs, b.k, start, 1e-9, 1e-9);
  EXPECT_LT((r.cam_from_world.translation() - start.translation()).norm(), 1e-6);
  EXPECT_GT(r.rms_px, 10.0);  // 0.2 deg at 20000 px is about 70 px
}

TEST(PoseFromLines, RefusesFewPairsAndBadSigmas) {
  Bench b = make_bench();
  EXPECT_THROW(refine_pose_from_lines(b.pairs, b.k, b.truth, 0.0, 1.0), Error);
  b.pairs.pairs.resize(2);
  EXPECT_THROW(refine_pose_from_lines(b.pairs, b.k, b.truth, 1.0, 1.0), Error);
}

}  // namespace
}  // namespace loupe::calib
