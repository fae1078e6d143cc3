#include "hw/simulated_faults.h"

#include "core/error.h"

namespace loupe::hw {
namespace {

template <typename Map>
std::string names_of(const Map& map) {
  std::string out;
  for (const auto& [name, hook] : map) out += (out.empty() ? "" : ", ") + name;
  return out.empty() ? "none" : out;
}

}  // namespace

std::shared_ptr<AxisFaultHook> SimulatedFaults::axis_hook(const std::string& axis) {
  auto& hook = axes_[axis];
  if (!hook) hook = std::make_shared<AxisFaultHook>();
  return hook;
}

std::shared_ptr<CameraFaultHook> SimulatedFaults::camera_hook(const std::string& camera) {
  auto& hook = cameras_[camera];
  if (!hook) hook = std::make_shared<CameraFaultHook>();
  return hook;
}

void SimulatedFaults::drop_frames(const std::string& camera, int frames) {
  const auto it = cameras_.find(camera);
  if (it == cameras_.end()) {
    throw Error("fault injection: the simulated bench has no camera '" + camera + "' (cameras: " +
                names_of(cameras_) + ")");
  }
  if (frames < 0) throw Error("fault injection: camera '" + camera + "': frames to drop must be >= 0");
  it->second->frames_to_drop = frames;
}

void SimulatedFaults::stall_axis(const std::string& axis, bool stalled) {
  const auto it = axes_.find(axis);
  if (it == axes_.end()) {
    throw Error("fault injection: the simulated bench has no axis '" + axis + "' (axes: " + names_of(axes_) + ")");
  }
  it->second->stalled = stalled;
}

void SimulatedFaults::clear() {
  for (auto& [name, hook] : axes_) hook->stalled = false;
  for (auto& [name, hook] : cameras_) hook->frames_to_drop = 0;
}

nlohmann::json SimulatedFaults::to_json() const {
  nlohmann::json j;
  j["stalled_axes"] = nlohmann::json::array();
  for (const auto& [name, hook] : axes_) {
    if (hook->stalled) j["stalled_axes"].push_back(name);
  }
  j["frames_to_drop"] = nlohmann::json::object();
  j["frames_dropped"] = nlohmann::json::object();
  for (const auto& [name, hook] : cameras_) {
    if (hook->frames_to_drop > 0) j["frames_to_drop"][name] = hook->frames_to_drop;
    if (hook->frames_dropped > 0) j["frames_dropped"][name] = hook->frames_dropped;
  }
  return j;
}

}  // namespace loupe::hw
