#pragma once
// A bench configuration (JSON; schema in docs/bench-format.md): the nominal scene (parts and
// cameras), the stages that carry parts and cameras, per-camera imaging settings, and how far the
// simulated truth departs from the nominal.
#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hw/bench.h"
#include "hw/contact.h"
#include "hw/motion_layer.h"
#include "hw/stepper_axis.h"
#include "render/scene.h"

namespace loupe::hw {

// Standard deviations of the seeded differences between the world as made and the nominal.
struct TruthDeviations {
  double camera_position_mm = 0.02;
  double camera_rotation_deg = 0.1;
  double focal_length_rel = 0.003;     // fx, fy (pinhole) or px_per_mm (telecentric), relative
  double principal_point_px = 3.0;
  double part_position_mm = 0.005;
  double part_rotation_deg = 0.05;
  double part_scale_rel = 0.0005;      // manufacturing: isotropic scale of each part
  double axis_misalignment_deg = 0.05;
  double axis_scale_rel = 0.001;
  // When set, the parts' departures (position, rotation, scale) draw from this seed instead of
  // the bench's: benches with one seed and other part seeds share their cameras and stages as
  // made (one calibration serves them all) and differ in their parts (Monte-Carlo trials).
  std::optional<std::uint64_t> part_seed;
  // The bench as made departs from its nominal by this many times the standard deviations above
  // (which stay what the bench file declares: the tolerances a procedure may assume). 3: a bench
  // made three times worse than declared, to see what a procedure does with it. The same seed
  // gives the same departures, scaled.
  double deviation_scale = 1.0;
  // The standard deviations the simulated world draws from: the declared ones times deviation_scale.
  TruthDeviations as_made() const;
};

struct AxisConfig {
  StepperAxisOptions drive;         // name, kind, resolution, speed, lag, backlash, travel
  AxisLimits limits;                // the motion layer's soft limits, max step, max speed
  Eigen::Vector3d direction{1, 0, 0};  // unit, world frame: translation direction or rotation axis
  Eigen::Vector3d pivot_mm{0, 0, 0};   // a point on a rotation axis (world, at the initial pose)
};

struct StageConfig {
  std::string name;
  StageRole role = StageRole::kOther;
  std::vector<std::string> carries_models;
  std::vector<std::string> carries_cameras;
  std::vector<AxisConfig> axes;  // applied in order: the first is the outermost
};

struct CameraImagingConfig {
  std::string camera;
  // The zoom lens: magnification relative to the scene's intrinsics, within this range
  // ([1, 1]: a fixed lens). Paper 000's 0.47-4.5x zoom at the scene's 1.5x is [0.313, 3].
  double zoom_min = 1.0, zoom_max = 1.0;
  nlohmann::json imaging;  // parsed by the image-formation stage (key paths kept for errors)
  std::string key_path;    // "cameras[1].imaging"
};

// The devices of a hardware bench; axes keep their stage's limits and role from "stages".
struct HardwareCameraConfig {
  std::string name;    // a camera of the scene
  std::string driver;  // "aravis", "opencv" or "sequence"
  std::string device;  // Aravis id / OpenCV source / sequence folder
  std::string pixel_format = "Mono8";
  double timeout_s = 2.0;
};
struct HardwareAxisConfig {
  std::string name;    // an axis of "stages"
  std::string driver;  // "shot"
  std::string port;
  int baud = 9600;
  bool rtscts = true;
  int channel = 1;
  double pulses_per_unit_cfg = 0;  // pulses per um (translation) or per deg (rotation)
  int timeout_ms = 1000;
};
struct HardwareConfig {
  std::vector<HardwareCameraConfig> cameras;
  std::vector<HardwareAxisConfig> axes;
};

struct BenchConfig {
  std::filesystem::path file;
  std::string name;
  Scene nominal;
  std::uint64_t seed = 1;
  TruthDeviations truth;
  std::vector<StageConfig> stages;
  std::vector<CameraImagingConfig> cameras;
  std::vector<ContactRule> contacts;
  std::optional<HardwareConfig> hardware;
  // Not read from the file: the simulated bench's stages reached over the real SHOT serial driver,
  // each pair of axes behind a simulated controller on a pseudo-terminal (hardware in the loop:
  // `loupe run --serial-stages`, hw/serial_stages.h).
  bool serial_stages = false;
};

// Reads and checks a bench file; errors name the file and the key path. Axis and camera names
// must be unique and every stage must carry models and cameras the scene has.
BenchConfig load_bench_config(const std::filesystem::path& file);

}  // namespace loupe::hw
