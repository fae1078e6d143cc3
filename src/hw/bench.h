#pragma once
// A bench: named cameras and stages, every motion through one motion layer. Two kinds: the
// simulated bench (the default) and a hardware bench of real drivers, both built from a bench
// file (docs/bench-format.md) by open_bench().
#include <memory>
#include <string>
#include <vector>

#include "hw/camera_device.h"
#include "hw/motion_layer.h"

namespace loupe::hw {

struct BenchConfig;

// What a stage is for, as both papers' benches have them.
enum class StageRole {
  kManipulator,       // 3-DOF translation (paper 000, carries B)
  kRotationPlatform,  // 3-DOF rotation (paper 000, adjusts B)
  kFocusDrive,        // moves one camera along its optical axis
  kObjectStage,       // vertical object / assembly stage (paper 002, carries rod and block)
  kCarrier,           // gripper carrier (paper 002, carries gripper, peg and CCD-3)
  kGripper,           // microgripper jaws: position = opening
  kOther,
};

StageRole stage_role_from_string(const std::string& name);  // throws naming the role
const char* to_string(StageRole role);

struct StageGroup {
  std::string name;
  StageRole role = StageRole::kOther;
  std::vector<std::string> axes;  // in the order the stage lists them
};

class Bench {
 public:
  virtual ~Bench() = default;
  virtual std::string name() const = 0;
  virtual bool simulated() const = 0;

  virtual std::vector<std::string> camera_names() const = 0;
  // Throws loupe::Error listing the cameras when there is no such camera.
  virtual CameraDevice& camera(const std::string& name) = 0;
  virtual MotionLayer& motion() = 0;
  virtual const std::vector<StageGroup>& stages() const = 0;
  // For implementations: the error for a camera the bench has not got, listing those it has.
  [[noreturn]] void no_such_camera(const std::string& name) const;
  // The stage with this role (the first one); throws naming the role when there is none.
  const StageGroup& stage(StageRole role) const;

  // Lets time pass while the stages move: the simulated bench advances its clock (instantly on
  // the wall clock), a hardware bench sleeps and polls its axes.
  virtual void wait(double seconds) = 0;
  // Waits until no axis moves or timeout_s passes; returns the time it took (bench time).
  virtual double settle(double timeout_s = 60.0) = 0;
};

// The simulated bench, or, when the file has a "hardware" section and simulate is false, the
// hardware bench. Throws loupe::Error (naming the device) when a device cannot be opened.
std::unique_ptr<Bench> open_bench(const BenchConfig& config, bool simulate = false);

}  // namespace loupe::hw
