// Google Benchmark: paper 002's step-wise virtual calibration with 8 line pairs (a CCD-3-like
// camera: 45 deg down, 60 mm away, 4 um/px; block and rod edges; endpoints with 0.15 px noise),
// its linear initialisation alone, and the one-shot Levenberg-Marquardt baseline.
#include <benchmark/benchmark.h>

#include <random>

#include "calib/virtual_calibration.h"
#include "calib/virtual_linear_init.h"
#include "calib/virtual_one_shot_calibration.h"
#include "core/units.h"

namespace loupe::calib {
namespace {

constexpr double kU0 = 1231.7, kV0 = 1018.2;

VirtualPsi truth() {
  VirtualPsi p;
  p.eye = {0.4518, -63.395, 42.381};
  p.alpha = deg_to_rad(45.1);
  p.beta = deg_to_rad(0.1);
  p.gamma = deg_to_rad(-0.12);
  p.alpha_x = 15040.0;
  p.alpha_y = 15050.0;
  return p;
}

PinholeIntrinsics step1() {
  PinholeIntrinsics k;
  k.fx = 15000.0;
  k.fy = 15010.0;
  k.cx = kU0;
  k.cy = kV0;
  return k;
}

LinePairSet eight_pairs() {
  const Eigen::Vector3d o(0.0, -20.0, 0.04419);
  const std::vector<std::array<Eigen::Vector3d, 2>> segments = {
      {o + Eigen::Vector3d(-3, 1, -1), o + Eigen::Vector3d(-1.2, 1, -1)},
      {o + Eigen::Vector3d(1.2, 1, -1), o + Eigen::Vector3d(3, 1, -1)},
      {o + Eigen::Vector3d(-3, 1, -4), o + Eigen::Vector3d(3, 1, -4)},
      {o + Eigen::Vector3d(-3, 1, -4), o + Eigen::Vector3d(-3, 1, -1)},
      {o + Eigen::Vector3d(3, 1, -4), o + Eigen::Vector3d(3, 1, -1)},
      {o + Eigen::Vector3d(-3, 1, -1), o + Eigen::Vector3d(-3, 9, -1)},
      {o + Eigen::Vector3d(3, 1, -1), o + Eigen::Vector3d(3, 9, -1)},
      {o + Eigen::Vector3d(-1, 0, 0), o + Eigen::Vector3d(-1, 9, 0)}};
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 0.15);
  const VirtualPsi psi = truth();
  LinePairSet set;
  for (const auto& s : segments) {
    LinePair p;
    p.model = s;
    for (int e = 0; e < 2; ++e) {
      const double t = e == 0 ? 0.1 : 0.9;
      p.image[e] = project_psi(psi, kU0, kV0, s[0] + t * (s[1] - s[0])) + Eigen::Vector2d(n(rng), n(rng));
    }
    set.pairs.push_back(p);
  }
  return set;
}

void BM_VirtualCalibrationStepWise8Pairs(benchmark::State& state) {
  const LinePairSet set = eight_pairs();
  for (auto _ : state) {
    VirtualCalibrationResult r = calibrate_virtual_camera(set, step1(), std::nullopt);
    benchmark::DoNotOptimize(r.residual_px);
  }
}
BENCHMARK(BM_VirtualCalibrationStepWise8Pairs)->Unit(benchmark::kMicrosecond);

void BM_VirtualCalibrationStepWiseAndFull8Pairs(benchmark::State& state) {
  const LinePairSet set = eight_pairs();
  VirtualCalibrationOptions o;
  o.refine_full = true;
  for (auto _ : state) {
    VirtualCalibrationResult r = calibrate_virtual_camera(set, step1(), std::nullopt, o);
    benchmark::DoNotOptimize(r.residual_px);
  }
}
BENCHMARK(BM_VirtualCalibrationStepWiseAndFull8Pairs)->Unit(benchmark::kMicrosecond);

void BM_VirtualLinearInitialisation8Pairs(benchmark::State& state) {
  const LinePairSet set = eight_pairs();
  for (auto _ : state) {
    VirtualPsi p = linear_initialisation(set.pairs, step1());
    benchmark::DoNotOptimize(p.alpha);
  }
}
BENCHMARK(BM_VirtualLinearInitialisation8Pairs)->Unit(benchmark::kMicrosecond);

void BM_VirtualCalibrationOneShotLm8Pairs(benchmark::State& state) {
  const LinePairSet set = eight_pairs();
  const VirtualPsi start = linear_initialisation(set.pairs, step1());
  for (auto _ : state) {
    VirtualCalibrationResult r = calibrate_virtual_camera_one_shot(set, step1(), start);
    benchmark::DoNotOptimize(r.residual_px);
  }
}
BENCHMARK(BM_VirtualCalibrationOneShotLm8Pairs)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace loupe::calib

BENCHMARK_MAIN();
