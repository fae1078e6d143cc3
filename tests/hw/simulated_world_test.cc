#include "hw/simulated_world.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/units.h"

namespace loupe::hw {
namespace {

std::filesystem::path bench_file(const std::string& name) {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return std::filesystem::absolute(std::filesystem::path(dir != nullptr ? dir : ".") / "assets/benches" / name);
}

TEST(SimulatedWorld, TruthDepartsFromTheNominalByAboutTheConfiguredAmounts) {
  const BenchConfig config = load_bench_config(bench_file("paper002.json"));
  const SimulatedWorld world(config);
  const Scene truth = world.true_scene();
  for (const auto& nominal : config.nominal.cameras) {
    const Camera& real = truth.camera(nominal.name);
    const Eigen::Isometry3d diff = real.cam_from_world * nominal.cam_from_world.inverse();
    const double angle_deg = rad_to_deg(Eigen::AngleAxisd(diff.linear()).angle());
    EXPECT_GT(angle_deg, 1e-4) << nominal.name;  // not the nominal
    EXPECT_LT(angle_deg, 0.6) << nominal.name;   // about 0.1 deg per axis, not more than 6 sigma
    const double rel = real.pinhole().fx / nominal.pinhole().fx - 1;
    EXPECT_NE(rel, 0.0);
    EXPECT_LT(std::abs(rel), 0.02);
  }
  for (std::size_t i = 0; i < truth.models.size(); ++i) {
    const Eigen::Vector3d offset =
        truth.models[i].world_from_model.translation() - config.nominal.models[i].world_from_model.translation();
    EXPECT_GT(offset.norm(), 0.0);
    EXPECT_LT(offset.norm(), 0.05);
  }
}

TEST(SimulatedWorld, SameSeedSameWorldOtherSeedAnother) {
  BenchConfig config = load_bench_config(bench_file("paper002.json"));
  const auto a = SimulatedWorld(config).truth_json();
  const auto b = SimulatedWorld(config).truth_json();
  EXPECT_EQ(a, b);
  config.seed = 2;
  EXPECT_NE(SimulatedWorld(config).truth_json(), a);
}

// Monte-Carlo trials share one bench as made (one calibration) and vary its parts: a part seed
// changes the parts only, and leaves the cameras exactly as the bench's seed alone makes them.
TEST(SimulatedWorld, APartSeedChangesThePartsAndNothingElse) {
  BenchConfig plain = load_bench_config(bench_file("paper000.json"));
  BenchConfig a = plain, b = plain;
  a.truth.part_seed = 11;
  b.truth.part_seed = 12;
  const Scene tp = SimulatedWorld(plain).true_scene(), ta = SimulatedWorld(a).true_scene(),
              tb = SimulatedWorld(b).true_scene();
  for (const auto& cam : tp.cameras) {
    EXPECT_TRUE(ta.camera(cam.name).cam_from_world.isApprox(cam.cam_from_world, 0.0)) << cam.name;
    EXPECT_TRUE(tb.camera(cam.name).cam_from_world.isApprox(cam.cam_from_world, 0.0)) << cam.name;
    EXPECT_EQ(ta.camera(cam.name).telecentric().sx, cam.telecentric().sx) << cam.name;
  }
  for (const auto& m : tp.models) {
    const Eigen::Vector3d pa = ta.model(m.name).world_from_model.translation();
    const Eigen::Vector3d pb = tb.model(m.name).world_from_model.translation();
    EXPECT_GT((pa - pb).norm(), 1e-6) << m.name;
    EXPECT_GT((pa - m.world_from_model.translation()).norm(), 1e-6) << m.name;
  }
  // The same part seed gives the same parts.
  const Scene ta2 = SimulatedWorld(a).true_scene();
  for (const auto& m : ta.models) {
    EXPECT_TRUE(ta2.model(m.name).world_from_model.isApprox(m.world_from_model, 0.0)) << m.name;
  }
  EXPECT_EQ(SimulatedWorld(a).truth_json().at("part_seed"), 11);
}

// `loupe trials --deviation-scale 3`: the same bench as made, three times as far from its nominal
// in every respect the bench file declares a tolerance for, draw for draw.
TEST(SimulatedWorld, ADeviationScaleMakesTheSameBenchThatManyTimesFartherFromNominal) {
  const BenchConfig declared = load_bench_config(bench_file("paper002.json"));
  BenchConfig worse = declared;
  worse.truth.deviation_scale = 3.0;
  const SimulatedWorld wa(declared), wb(worse);
  const Scene a = wa.true_scene(), b = wb.true_scene();
  for (const auto& nominal : declared.nominal.cameras) {
    const Eigen::Isometry3d da = a.camera(nominal.name).cam_from_world * nominal.cam_from_world.inverse();
    const Eigen::Isometry3d db = b.camera(nominal.name).cam_from_world * nominal.cam_from_world.inverse();
    EXPECT_TRUE(db.translation().isApprox(3.0 * da.translation(), 1e-9)) << nominal.name;
    EXPECT_NEAR(Eigen::AngleAxisd(db.linear()).angle(), 3.0 * Eigen::AngleAxisd(da.linear()).angle(), 1e-12) << nominal.name;
    const double fa = a.camera(nominal.name).pinhole().fx / nominal.pinhole().fx - 1;
    const double fb = b.camera(nominal.name).pinhole().fx / nominal.pinhole().fx - 1;
    EXPECT_NEAR(fb, 3.0 * fa, 1e-12) << nominal.name;
  }
  for (const auto& m : declared.nominal.models) {
    const Eigen::Vector3d oa = a.model(m.name).world_from_model.translation() - m.world_from_model.translation();
    const Eigen::Vector3d ob = b.model(m.name).world_from_model.translation() - m.world_from_model.translation();
    EXPECT_TRUE(ob.isApprox(3.0 * oa, 1e-9)) << m.name;
  }
  // The declared tolerances stay what the file says; the truth says how the bench was made.
  EXPECT_EQ(worse.truth.camera_rotation_deg, declared.truth.camera_rotation_deg);
  EXPECT_DOUBLE_EQ(worse.truth.as_made().camera_rotation_deg, 3.0 * declared.truth.camera_rotation_deg);
  EXPECT_EQ(wb.truth_json().at("deviation_scale"), 3.0);
  EXPECT_FALSE(wa.truth_json().contains("deviation_scale"));
}

TEST(SimulatedWorld, TheBenchFileTakesADeviationScaleAndRefusesOneOutOfRange) {
  std::ifstream in(bench_file("paper002.json"));
  nlohmann::json j = nlohmann::json::parse(in);
  const auto dir = std::filesystem::temp_directory_path() / "loupe_deviation_scale_test";
  std::filesystem::create_directories(dir);
  // The scene is named relative to the bench file: keep it where it is.
  const std::filesystem::path scene = std::filesystem::absolute(bench_file("paper002.json").parent_path() / j.at("scene").get<std::string>());
  j["scene"] = scene.string();
  auto load_with = [&](const nlohmann::json& scale) {
    j["truth"]["deviation_scale"] = scale;
    const auto file = dir / "bench.json";
    std::ofstream(file) << j.dump();
    return load_bench_config(file);
  };
  EXPECT_EQ(load_with(3).truth.deviation_scale, 3.0);
  for (const nlohmann::json& bad : {nlohmann::json(0), nlohmann::json(-1), nlohmann::json(101), nlohmann::json("x")}) {
    EXPECT_THROW(
        try { load_with(bad); } catch (const Error& e) {
          EXPECT_THAT(e.what(), ::testing::HasSubstr("deviation_scale")) << bad;
          throw;
        },
        Error)
        << bad;
  }
  std::filesystem::remove_all(dir);
}

TEST(SimulatedWorld, AStageMoveCarriesItsPartsAndCameraByTheTrueTravel) {
  const BenchConfig config = load_bench_config(bench_file("paper002.json"));
  SimulatedWorld world(config);
  const Scene before = world.true_scene();
  world.motion().move_by("cx", um_to_mm(150));
  const double t = world.settle();
  EXPECT_GT(t, 0.15);  // 150 um at 1 mm/s takes simulated time
  EXPECT_DOUBLE_EQ(world.motion().status("cx").position, 0.150);  // the encoder says 150 um
  const Scene after = world.true_scene();
  const Eigen::Vector3d moved = after.model("peg").world_from_model.translation() -
                                before.model("peg").world_from_model.translation();
  // The true travel: 150 um minus half the 2 um backlash, times (1 + scale error), along a
  // slightly misaligned X.
  EXPECT_NEAR(moved.norm(), 0.149, 0.001);
  EXPECT_GT(moved.x(), 0.99 * moved.norm());
  EXPECT_NE(moved.norm(), 0.150);
  // The eye-in-hand camera rides along; the rod does not.
  const Eigen::Vector3d cam_moved = after.camera("CCD-3").cam_from_world.inverse().translation() -
                                    before.camera("CCD-3").cam_from_world.inverse().translation();
  EXPECT_NEAR((cam_moved - moved).norm(), 0.0, 1e-12);
  EXPECT_EQ(after.model("rod").world_from_model.matrix(), before.model("rod").world_from_model.matrix());
}

TEST(SimulatedWorld, RotationPlatformTurnsAboutItsPivot) {
  const BenchConfig config = load_bench_config(bench_file("paper000.json"));
  SimulatedWorld world(config);
  const Scene before = world.true_scene();
  world.motion().move_by("rx", deg_to_rad(1.0));
  world.settle();
  const Scene after = world.true_scene();
  const Eigen::Matrix3d turn = after.model("B").world_from_model.linear() *
                               before.model("B").world_from_model.linear().transpose();
  EXPECT_NEAR(rad_to_deg(Eigen::AngleAxisd(turn).angle()), 1.0, 0.01);
  // A 3 deg step is beyond the 2 deg per command the motion layer allows.
  EXPECT_THROW(world.motion().move_by("rz", deg_to_rad(3.0)), MotionRefused);
}

TEST(SimulatedWorld, FocusDriveMovesItsCameraAlongTheOpticalAxis) {
  const BenchConfig config = load_bench_config(bench_file("paper000.json"));
  SimulatedWorld world(config);
  const Camera before = world.true_camera("C1");
  world.motion().move_by("f1", 0.5);
  world.settle();
  const Camera after = world.true_camera("C1");
  const Eigen::Vector3d shift = after.cam_from_world.inverse().translation() - before.cam_from_world.inverse().translation();
  const Eigen::Vector3d axis = before.cam_from_world.inverse().linear().col(2);
  EXPECT_NEAR(shift.norm(), 0.5, 0.005);
  EXPECT_GT(std::abs(shift.normalized().dot(axis)), 0.9999);
}

TEST(SimulatedWorld, ZoomScalesTrueAndNominalFocalLengthsWithinItsRange) {
  const BenchConfig config = load_bench_config(bench_file("paper002.json"));
  SimulatedWorld world(config);
  const double true_fx = world.true_camera("CCD-3").pinhole().fx;
  const double true_cx = world.true_camera("CCD-3").pinhole().cx;
  const double nominal_fx = world.nominal_scene().camera("CCD-3").pinhole().fx;
  world.set_zoom("CCD-3", 4.0 / 3.0);  // 4 um/px -> 3 um/px
  EXPECT_NEAR(world.true_camera("CCD-3").pinhole().fx, true_fx * 4 / 3, 1e-9);
  EXPECT_NEAR(world.nominal_scene().camera("CCD-3").pinhole().fx, nominal_fx * 4 / 3, 1e-9);
  EXPECT_DOUBLE_EQ(world.true_camera("CCD-3").pinhole().cx, true_cx);  // about the principal point
  EXPECT_EQ(world.truth_json()["cameras"]["CCD-3"]["zoom"], 4.0 / 3.0);
  EXPECT_THROW(world.set_zoom("CCD-3", 2.0), Error);  // beyond the 3-5 um/px lens
  EXPECT_THROW(world.set_zoom("CCD-1", 1.1), Error);  // a fixed lens
  EXPECT_THROW(world.set_zoom("CCD-9", 1.0), Error);
}

TEST(BenchConfig, ErrorsNameTheKey) {
  const auto dir = std::filesystem::temp_directory_path() / ("loupe_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ifstream in(bench_file("paper002.json"));
  nlohmann::json j = nlohmann::json::parse(in);
  j["scene"] = bench_file("../scenes/paper002.json").lexically_normal().string();
  j["stages"][1]["axes"][0]["resolution_um"] = "fine";
  std::ofstream(dir / "bad.json") << j.dump();
  try {
    load_bench_config(dir / "bad.json");
    FAIL() << "accepted a bad resolution";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("stages[1].axes[0].resolution_um: expected a number"));
  }
  j["stages"][1]["axes"][0]["resolution_um"] = 1;
  j["stages"][1]["carries_models"][0] = "nothing";
  std::ofstream(dir / "bad.json") << j.dump();
  EXPECT_THROW(load_bench_config(dir / "bad.json"), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace loupe::hw
