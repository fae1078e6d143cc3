#pragma once
// The simulated bench, the default when no hardware is configured: the simulated world (true
// parts, cameras, stages, contacts, clock), its motion layer, and its cameras rendering with one
// headless OpenGL context. What a procedure may use: the Bench interface.
// What tests and reports may use as well: world() (the truth API) and truth_json().
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hw/bench.h"
#include "hw/bench_config.h"
#include "hw/simulated_camera.h"
#include "hw/simulated_faults.h"
#include "hw/simulated_world.h"
#include "render/gl_context.h"
#include "render/renderer.h"

namespace loupe::hw {

class SimulatedBench : public Bench {
 public:
  // Without a context, the bench makes a headless EGL one (throws loupe::Error if there is none).
  explicit SimulatedBench(const BenchConfig& config, GlContext* context = nullptr);
  ~SimulatedBench() override;

  std::string name() const override { return world_.config().name; }
  bool simulated() const override { return true; }
  MotionLayer& motion() override { return world_.motion(); }
  CameraDevice& camera(const std::string& name) override;
  std::vector<std::string> camera_names() const override;
  const std::vector<StageGroup>& stages() const override { return stages_; }
  void wait(double seconds) override { world_.advance(seconds); }
  double settle(double timeout_s = 60.0) override { return world_.settle(timeout_s); }

  const SimulatedWorld& world() const { return world_; }
  // Fault injection (hw/simulated_faults.h): lost frames of a camera, stalled axes.
  SimulatedFaults& faults() { return faults_; }
  const SimulatedFaults& faults() const { return faults_; }
  // The simulated SHOT controllers behind the axes when the config asks for serial stages (their
  // faults: NG, garbage, silence, a cut line); null otherwise.
  SerialStages* serial_stages() { return world_.serial_stages(); }
  // The calibration target holder (see SimulatedWorld::hold_target).
  void hold_target(const std::string& name, std::shared_ptr<const Model> target,
                   const Eigen::Isometry3d& world_from_target) {
    world_.hold_target(name, std::move(target), world_from_target);
  }
  void release_target() { world_.release_target(); }
  // The zoom lens of a camera (see SimulatedWorld::set_zoom).
  void set_zoom(const std::string& camera, double zoom);
  // The world's truth with what a frame of `camera` was taken with (its id and time).
  nlohmann::json frame_truth(const std::string& camera, const Frame& frame) const;

 private:
  SimulatedFaults faults_;  // before world_: its axes take their hooks from it
  SimulatedWorld world_;
  std::unique_ptr<GlContext> own_context_;
  std::unique_ptr<Renderer> renderer_;
  std::map<std::string, std::unique_ptr<SimulatedCamera>> cameras_;
  std::vector<std::string> camera_order_;
  std::vector<StageGroup> stages_;
};

// The stage groups a bench file describes.
std::vector<StageGroup> stage_groups(const BenchConfig& config);

}  // namespace loupe::hw
