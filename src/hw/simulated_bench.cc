#include "hw/simulated_bench.h"

#include "core/error.h"
#include "render/egl_context.h"

namespace loupe::hw {

std::vector<StageGroup> stage_groups(const BenchConfig& config) {
  std::vector<StageGroup> groups;
  for (const StageConfig& s : config.stages) {
    StageGroup g{s.name, s.role, {}};
    for (const AxisConfig& a : s.axes) g.axes.push_back(a.drive.name);
    groups.push_back(g);
  }
  return groups;
}

namespace {

// The config with a fault hook in every drive (the world builds its drives from it).
BenchConfig with_fault_hooks(BenchConfig config, SimulatedFaults& faults) {
  for (StageConfig& stage : config.stages) {
    for (AxisConfig& axis : stage.axes) axis.drive.fault = faults.axis_hook(axis.drive.name);
  }
  return config;
}

}  // namespace

SimulatedBench::SimulatedBench(const BenchConfig& config, GlContext* context)
    : world_(with_fault_hooks(config, faults_)), stages_(stage_groups(config)) {
  if (context == nullptr) {
    own_context_ = EglContext::create();
    context = own_context_.get();
  }
  renderer_ = std::make_unique<Renderer>(*context);
  for (const Camera& cam : config.nominal.cameras) {
    cameras_[cam.name] =
        std::make_unique<SimulatedCamera>(cam.name, world_, *renderer_, imaging_options_for(config, cam.name));
    cameras_[cam.name]->set_fault_hook(faults_.camera_hook(cam.name));
    camera_order_.push_back(cam.name);
  }
}

SimulatedBench::~SimulatedBench() {
  cameras_.clear();
  renderer_.reset();  // before its context
}

CameraDevice& SimulatedBench::camera(const std::string& name) {
  auto it = cameras_.find(name);
  if (it == cameras_.end()) no_such_camera(name);
  return *it->second;
}

std::vector<std::string> SimulatedBench::camera_names() const { return camera_order_; }

void SimulatedBench::set_zoom(const std::string& camera, double zoom) {
  world_.set_zoom(camera, zoom);
  auto it = cameras_.find(camera);
  if (it != cameras_.end()) it->second->optics_changed();
}

nlohmann::json SimulatedBench::frame_truth(const std::string& camera, const Frame& frame) const {
  nlohmann::json j = world_.truth_json();
  j["frame"] = {{"camera", camera}, {"frame_id", frame.frame_id}, {"timestamp_s", frame.timestamp_s}};
  if (world_.contact()) j["contact"] = *world_.contact();
  return j;
}

}  // namespace loupe::hw
