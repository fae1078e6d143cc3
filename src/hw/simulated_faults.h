#pragma once
// Fault injection on the simulated bench (issue 6: "a fault injected into the simulated bench (a
// lost frame, a stalled stage) stops a procedure safely with its reason in the log"). Two faults:
//   - a lost frame: the next N grabs of a camera throw loupe::Error ("camera 'C1': frame lost
//     (injected fault)"), as a real camera that times out does;
//   - a stalled axis: the drive stops moving while its controller keeps reporting the move (its
//     status says moving, its encoder stays where it stalled), as a stepper that lost its steps
//     against a jam does. Nothing reports a fault: a procedure must notice that the encoder did
//     not reach the target within its timeout.
// The hooks are small shared objects: the simulated bench hands one to each drive and camera it
// builds, and SimulatedFaults switches them. Nothing here touches the truth or the motion layer.
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace loupe::hw {

// Read by a StepperAxis at each integration step.
struct AxisFaultHook {
  bool stalled = false;
};

// Read by a SimulatedCamera at each grab.
struct CameraFaultHook {
  int frames_to_drop = 0;  // the next grabs that throw "frame lost"
  int frames_dropped = 0;  // how many were dropped so far
};

class SimulatedFaults {
 public:
  // The hook of an axis or camera, made on first use (the bench registers every one it has).
  std::shared_ptr<AxisFaultHook> axis_hook(const std::string& axis);
  std::shared_ptr<CameraFaultHook> camera_hook(const std::string& camera);

  // The next `frames` grabs of `camera` are lost. Throws loupe::Error for a camera the bench has
  // not got (listing those it has) or frames < 0.
  void drop_frames(const std::string& camera, int frames);
  // Stalls (or frees) an axis. Throws loupe::Error for an axis the bench has not got.
  void stall_axis(const std::string& axis, bool stalled = true);
  // Removes every injected fault.
  void clear();

  // {"stalled_axes": [...], "frames_to_drop": {"C1": 2}, "frames_dropped": {...}}.
  nlohmann::json to_json() const;

 private:
  std::map<std::string, std::shared_ptr<AxisFaultHook>> axes_;
  std::map<std::string, std::shared_ptr<CameraFaultHook>> cameras_;
};

}  // namespace loupe::hw
