#pragma once
// The simulated bench's world: the parts and cameras as they really are (seeded departures from
// the nominal: part scale and placement, camera intrinsics and poses, stage axis directions and
// scales), the stepper-driven stages that carry them, and the simulated clock. Only commanded and
// encoder positions leave it through the motion layer; true_scene() and truth_json() are the
// separate truth API for tests and reports.
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hw/bench_config.h"
#include "hw/motion_layer.h"
#include "hw/serial_stages.h"
#include "hw/sim_clock.h"
#include "hw/stepper_axis.h"
#include "render/scene.h"

namespace loupe::hw {

class SimulatedWorld {
 public:
  explicit SimulatedWorld(const BenchConfig& config);

  MotionLayer& motion() { return motion_; }
  const MotionLayer& motion() const { return motion_; }
  const SimClock& clock() const { return clock_; }
  // With the bench config's serial_stages: the simulated SHOT controllers every axis goes through
  // (for injected faults); null otherwise.
  SerialStages* serial_stages() { return serial_.get(); }

  // Advances the simulated time, moving every axis, in steps of at most 1 ms. After each step the
  // contact rules are checked: a contact stops every axis where it happened and latches a fault
  // in the motion layer ("contact: ...").
  void advance(double dt_s);
  // The contact that stopped the stages, if any (cleared by clear_contact()).
  const std::optional<std::string>& contact() const { return contact_; }
  void clear_contact() { contact_.reset(); }
  // Advances in small steps until no axis moves (or max_s passes); returns the time taken.
  double settle(double max_s = 60.0, double step_s = 0.005);

  // The nominal scene (what loupe is told) and the true one at the current stage positions.
  // Both at the current zoom of each camera (set_zoom).
  Scene nominal_scene() const;
  Scene true_scene() const;
  // The true camera (intrinsics and pose) now; throws naming a camera the bench has not got.
  Camera true_camera(const std::string& name) const;

  // The zoom lens of a camera: magnification relative to the scene's intrinsics, within the
  // bench file's zoom_range. It scales the focal lengths (px/mm for telecentric cameras) of the
  // true and the nominal camera alike about the principal point. Throws outside the range.
  void set_zoom(const std::string& camera, double zoom);
  double zoom(const std::string& camera) const;

  // Everything true: camera intrinsics and poses, part poses and scales, axis positions and
  // directions, the clock.
  nlohmann::json truth_json() const;

  // The calibration target holder (the wizard's target on the simulated bench): a model, such as
  // the chessboard scaled to the camera's field, held at world_from_target. While held it is part
  // of the true scene, so every camera images it like any part (rendered, defocused, noisy); it is
  // never in the nominal scene, since loupe is not told where the operator holds it. The operator
  // clears the field for it: while it is held the bench's parts are not rendered (their contacts
  // still apply).
  void hold_target(const std::string& name, std::shared_ptr<const Model> target,
                   const Eigen::Isometry3d& world_from_target);
  void release_target();
  // Where the target is held (truth), if it is.
  std::optional<Eigen::Isometry3d> world_from_target() const;

  const BenchConfig& config() const { return config_; }

 private:
  struct TrueAxis {
    std::shared_ptr<StepperAxis> drive;
    Eigen::Vector3d direction;  // misaligned
    Eigen::Vector3d pivot_mm;
  };
  struct TrueStage {
    const StageConfig* config;
    std::vector<TrueAxis> axes;
  };
  // World motion of the stages carrying `model` (or camera) since the initial pose.
  Eigen::Isometry3d stage_motion(const std::string& name, bool is_camera) const;

  BenchConfig config_;
  Scene truth_initial_;  // true parts (scaled copies) and cameras at the initial stage positions
  std::vector<double> part_scales_;
  std::vector<TrueStage> stages_;
  // Held while the drives step or are read, and by the serial stages' controller threads.
  mutable std::recursive_mutex drives_mutex_;
  std::unique_ptr<SerialStages> serial_;  // before motion_, whose axes talk to it
  MotionLayer motion_;
  SimClock clock_;
  std::optional<std::string> contact_;
  std::map<std::string, double> zoom_;
  std::optional<SceneModel> target_;
};

}  // namespace loupe::hw
