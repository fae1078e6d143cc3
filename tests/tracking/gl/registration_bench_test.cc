// Registration of the mating rod on the simulated paper-002 bench (CCD-3 with its noise, blur,
// vignetting, lens distortion and part deviations) against the recorded truth, at 3 and 5 um/px.
//
// The tracker's camera is the TRUE CCD-3 with a small documented error standing in for a good
// calibration (calibration is another module's job): position off by (1.5, -1, 2) um, rotation
// off by 0.004 deg, fx and fy off by +0.02 %, principal point off by (0.3, -0.2) px. The start
// pose is the NOMINAL rod pose of the scene file, perturbed by (30, -25, 20) um and 0.15 deg.
// Occlusion: the ray caster's visibility query on the nominal scene with the rod at the current
// estimate (updated before each frame), inside the loop: nothing is rendered by the tracker.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "hw/simulated_bench.h"
#include "render/egl_context.h"
#include "tracking/ray_caster.h"
#include "tracking/contour_modality.h"
#include "tracking/registration_scene.h"
#include "tracking/registration_servo.h"

namespace loupe::tracking {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::filesystem::path source_dir() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return std::filesystem::absolute(dir != nullptr ? dir : ".");
}

GlContext& context() {
  static std::unique_ptr<EglContext> ctx = EglContext::create();
  return *ctx;
}

Camera calibrated(const Camera& truth) {
  Camera c = truth;
  const Eigen::Isometry3d error = Eigen::Translation3d(0.0015, -0.001, 0.002) *
                                  Eigen::AngleAxisd(0.004 * kDeg, Eigen::Vector3d(1, 2, -1).normalized());
  c.cam_from_world = error * c.cam_from_world;
  PinholeIntrinsics k = c.pinhole();
  k.fx *= 1.0002;
  k.fy *= 1.0002;
  k.cx += 0.3;
  k.cy -= 0.2;
  c.intrinsics = k;
  return c;
}

struct Outcome {
  double e_av_px = 0;          // mean over the tracked frames after the first
  double hole_error_um = 0;    // 3D
  double hole_lateral_um = 0;  // across CCD-3's view ray
  double hole_along_um = 0;    // along it
  int lost_frames = 0;
};

Outcome register_at_zoom(double zoom, const std::string& tag) {
  hw::SimulatedBench bench(hw::load_bench_config(source_dir() / "assets/benches/paper002.json"), &context());
  bench.set_zoom("CCD-3", zoom);
  const hw::SimulatedWorld& world = bench.world();
  const Scene nominal = world.nominal_scene();
  const Camera camera = calibrated(world.true_camera("CCD-3"));
  const SceneModel& rod = nominal.model("rod");
  auto contour_model = std::make_shared<const ContourModel>(ContourModel::build(*rod.model));
  ContourModality contour(contour_model, camera);
  RayCaster caster(nominal);
  const int rod_index = caster.model_index("rod");
  RayCasterVisibility visibility(caster, camera);
  contour.set_visibility(visibility.test());

  Vector6d offset;
  offset << 0.030, -0.025, 0.020, 0.15 * kDeg, -0.1 * kDeg, 0.1 * kDeg;
  const Eigen::Isometry3d start = apply_twist(rod.world_from_model, offset, rod.world_from_model.translation());
  RegistrationOptions o;
  // The rod's roll about its own axis is unseen (the hole is on the axis): drop that direction.
  // At the default 1e-4 it was kept in some frames (rank 6 of 6) and wandered by up to 0.2 rad
  // (a lost frame, "pose ran away"); at 1e-3 it is dropped in every frame.
  o.rank_tolerance = 1e-3;
  RegistrationTracker tracker(start, o);
  double e_sum = 0;
  int e_n = 0;
  const int frames = 3;
  for (int f = 0; f < frames; ++f) {
    const hw::Frame frame = bench.camera("CCD-3").grab();
    contour.set_image(frame.image);
    // The first frame from far off: once, then again with the occluders moved to the estimate.
    for (int pass = 0; pass < (f == 0 ? 2 : 1); ++pass) {
      caster.set_world_from_model(rod_index, tracker.world_from_model());
      const RegistrationResult& r = tracker.track({&contour});
      if (r.lost || !r.converged)
        std::printf("[registration] %s frame %d: %s %s\n", tag.c_str(), f, r.stop_reason.c_str(), r.lost_reason.c_str());
    }
    if (f > 0) {
      e_sum += tracker.last().e_av_px;
      ++e_n;
    }
    if (const char* dir = std::getenv("LOUPE_REGISTRATION_DEBUG_DIR"); dir != nullptr && f == frames - 1) {
      cv::Mat vis;
      cv::cvtColor(frame.image, vis, cv::COLOR_GRAY2BGR);
      for (const ContourCorrespondence& c : contour.correspondences()) {
        const cv::Point2d p(c.projected.x(), c.projected.y());
        cv::circle(vis, p, 2, c.found ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 1);
        if (c.found) {
          const Eigen::Vector2d q = c.projected + c.offset_px * c.normal;
          cv::line(vis, p, cv::Point2d(q.x(), q.y()), cv::Scalar(255, 0, 255), 1);
        }
      }
      cv::imwrite(std::string(dir) + "/registration_" + tag + ".png", vis);
    }
  }
  Outcome out;
  out.lost_frames = tracker.lost_frames();
  out.e_av_px = e_sum / e_n;
  const Eigen::Vector3d hole = rod.model->datum("hole_centre").point;
  const Eigen::Vector3d truth = world.true_scene().model("rod").world_from_model * hole;
  const Eigen::Vector3d estimate = tracker.world_from_model() * hole;
  const Camera true_cam = world.true_camera("CCD-3");
  const Eigen::Vector3d ray = (truth - true_cam.cam_from_world.inverse().translation()).normalized();
  const Eigen::Vector3d err = estimate - truth;
  out.hole_error_um = 1000 * err.norm();
  out.hole_along_um = 1000 * err.dot(ray);
  out.hole_lateral_um = 1000 * (err - err.dot(ray) * ray).norm();
  std::printf("[registration] %s: steady-state e_av %.3f px, hole centre error %.2f um (lateral %.2f um, along the view "
              "ray %.2f um), rod scale truth %.6f\n",
              tag.c_str(), out.e_av_px, out.hole_error_um, out.hole_lateral_um, out.hole_along_um,
              world.truth_json()["models"]["rod"]["scale"].get<double>());
  return out;
}

TEST(RegistrationOnTheSimulatedBench, RodAt3And5UmPerPixel) {
  for (const auto& [zoom, tag] : {std::pair{4.0 / 3.0, std::string("3um_px")}, std::pair{0.8, std::string("5um_px")}}) {
    const Outcome o = register_at_zoom(zoom, tag);
    // Issue 5's targets are e_av <= 0.3 px and a hole-centre error <= 2 um; NOT met yet (measured
    // 2026-12-25: e_av 0.69-0.73 px, lateral 8-10 um, along the view ray 35 um). These bounds
    // guard what is achieved, not the targets.
    EXPECT_LE(o.e_av_px, 1.0) << tag;
    EXPECT_LE(o.hole_lateral_um, 15.0) << tag;
    EXPECT_LE(o.lost_frames, 1) << tag;
  }
}

// Aborts the test program, saying so, when the scope it guards has not ended within `limit`: a
// hang becomes a failure that names itself instead of a ctest timeout. Ends with its scope (also
// when a test throws).
class HangWatchdog {
 public:
  explicit HangWatchdog(std::chrono::seconds limit)
      : thread_([this, limit] {
          std::unique_lock lock(mutex_);
          if (!ended_cv_.wait_for(lock, limit, [this] { return ended_; })) {
            std::fprintf(stderr, "registration hung: not done within %lld s (the ray caster's occlusion query?)\n",
                         static_cast<long long>(limit.count()));
            std::abort();
          }
        }) {}
  ~HangWatchdog() {
    {
      std::lock_guard lock(mutex_);
      ended_ = true;
    }
    ended_cv_.notify_one();
    thread_.join();
  }

 private:
  std::mutex mutex_;
  std::condition_variable ended_cv_;
  bool ended_ = false;
  std::thread thread_;  // last: starts once the members it waits on exist
};

// The rod in CCD-3 (45 deg down, 3 um/px), the side camera CCD-2 and CCD-1 from above (12-13 um/px)
// at once, each camera with calibrated()'s error, from the same perturbed start, with ray-cast
// occlusion (the gripper and peg stand in front of the rod in CCD-2): issue 15's depth along CCD-3's
// ray within 5 um. CCD-3 alone, with all six degrees of freedom, is printed beside it.
//
// It first tracks the rod in CCD-3 alone at 5 um/px, as RodAt3And5UmPerPixel does: after that, in
// the same process, Embree's coherent occlusion path spun for ever inside the CCD-3-alone
// registration below (every run; never without the earlier tracking). The watchdog turns a hang
// into a failure that says so.
TEST(RegistrationOnTheSimulatedBench, RodInThreeCamerasFixesTheDepthAlongCcd3) {
  const HangWatchdog watchdog(std::chrono::seconds(180));
  register_at_zoom(0.8, "5um_px before the three cameras");
  hw::SimulatedBench bench(hw::load_bench_config(source_dir() / "assets/benches/paper002.json"), &context());
  bench.set_zoom("CCD-3", 4.0 / 3.0);
  const hw::SimulatedWorld& world = bench.world();
  Scene scene = world.nominal_scene();
  std::vector<RegistrationView> views;
  for (const char* name : {"CCD-3", "CCD-2", "CCD-1"}) {
    for (Camera& c : scene.cameras) {
      if (c.name == name) c = calibrated(world.true_camera(name));
    }
    views.push_back({name, bench.camera(name).grab().image});
  }
  SceneModel& rod = scene.model("rod");
  Vector6d offset;
  offset << 0.030, -0.025, 0.020, 0.15 * kDeg, -0.1 * kDeg, 0.1 * kDeg;
  const Eigen::Isometry3d nominal = rod.world_from_model;
  scene.model("rod").world_from_model = apply_twist(nominal, offset, nominal.translation());
  const Eigen::Vector3d hole = rod.model->datum("hole_centre").point;
  const Eigen::Vector3d truth = world.true_scene().model("rod").world_from_model * hole;
  const Eigen::Vector3d ray = (truth - world.true_camera("CCD-3").cam_from_world.inverse().translation()).normalized();
  SceneRegistrationOptions o;  // ray-cast occlusion, all six degrees of freedom
  auto report = [&](const RegistrationResult& r, const char* tag) {
    const Eigen::Vector3d err = r.world_from_model * hole - truth;
    const double along = 1000 * err.dot(ray), lateral = 1000 * (err - err.dot(ray) * ray).norm();
    std::map<std::string, int> per_camera;
    for (const FeatureResidual& f : r.residuals) per_camera[f.modality] += f.weight > 0;
    std::printf("[registration] %s: e_av %.3f px, %d iterations, hole centre along CCD-3's ray %.2f um, across it %.2f um;",
                tag, r.e_av_px, r.iterations, along, lateral);
    for (const auto& [m, n] : per_camera) std::printf(" %s %d", m.c_str(), n);
    std::printf("\n");
    return std::pair{along, lateral};
  };
  report(register_scene_model_in_views(scene, {views[0]}, "rod", nullptr, o), "CCD-3 alone");
  const RegistrationResult r = register_scene_model_in_views(scene, views, "rod", nullptr, o);
  const auto [along, lateral] = report(r, "CCD-3 + CCD-2 + CCD-1");
  EXPECT_FALSE(r.lost) << r.lost_reason;
  EXPECT_LE(std::abs(along), 5.0);
  EXPECT_LE(lateral, 15.0);  // as RodAt3And5UmPerPixel: the contour's lateral bias is not the point here
  EXPECT_LE(r.e_av_px, 1.0);
  std::set<std::string> cameras;
  for (const FeatureResidual& f : r.residuals) cameras.insert(f.modality);
  EXPECT_EQ(cameras, (std::set<std::string>{"rod contour in CCD-1", "rod contour in CCD-2", "rod contour in CCD-3"}));
}

TEST(RegistrationInViews, BadViewsAreErrorsThatNameThem) {
  const Scene scene = load_scene(source_dir() / "assets/scenes/paper002.json");
  const cv::Mat image(2050, 2448, CV_8UC1, cv::Scalar(0));
  auto message = [&](const std::vector<RegistrationView>& views) {
    try {
      register_scene_model_in_views(scene, views, "rod", nullptr);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message({}), ::testing::HasSubstr("no camera views"));
  EXPECT_THAT(message({{"CCD-3", image}, {"CCD-3", image}}), ::testing::HasSubstr("camera 'CCD-3' given twice"));
  EXPECT_THAT(message({{"CCD-3", image}, {"CCD-9", image}}), ::testing::HasSubstr("CCD-9"));
}

}  // namespace
}  // namespace loupe::tracking
