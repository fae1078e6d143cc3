#pragma once
// Hardware in the loop on the simulated bench: every stage axis of the simulated world reached
// over loupe's real SHOT driver (SerialPort + ShotController + ShotAxis), through a pseudo-terminal
// to a simulated SHOT controller whose channels move the world's stepper drives. A procedure
// then runs over the same bytes, timeouts and replies as on a bench of SHOT controllers, while
// the world, its cameras and its truth stay the simulated bench's.
//
// The axes of each stage pair up on controllers in the bench file's order (two channels each, as
// a SHOT-302GS has); one pulse is one step of the drive. The drives are stepped by the world under
// `drives_mutex`, which the controllers' server threads take for every command and status they
// pass on (never the motion layer's lock, which the caller holds while it waits for a reply).
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hw/axis.h"
#include "hw/shot_simulator.h"
#include "hw/stepper_axis.h"

namespace loupe::hw {

class ShotController;

struct SerialStagesOptions {
  std::chrono::milliseconds reply_timeout{1000};  // the driver's, per reply (as on a real bench)
};

class SerialStages {
 public:
  // `drives` by stage, in the bench file's order. Throws loupe::Error when a pty cannot be had.
  SerialStages(const std::vector<std::vector<std::shared_ptr<StepperAxis>>>& drives, std::recursive_mutex& drives_mutex,
               const SerialStagesOptions& options = {});
  ~SerialStages();
  SerialStages(const SerialStages&) = delete;
  SerialStages& operator=(const SerialStages&) = delete;

  // The driver's axis for each drive, named as it is: what the motion layer gets.
  std::shared_ptr<Axis> axis(const std::string& name) const;

  // The simulated controller behind an axis (for injected faults) and its port; throws
  // loupe::Error naming an axis it has not got.
  ShotSimulator& controller(const std::string& axis);
  std::string port(const std::string& axis) const;
  // Every controller's port with the axes on its channels: {"/dev/pts/4": ["mx", "my"], ...}.
  std::map<std::string, std::vector<std::string>> ports() const;

 private:
  struct Link {
    std::unique_ptr<ShotSimulator> simulator;
    std::shared_ptr<ShotController> controller;
    std::vector<std::string> axes;
  };
  const Link& link(const std::string& axis) const;

  std::vector<Link> links_;
  std::map<std::string, std::shared_ptr<Axis>> axes_;
  std::map<std::string, std::size_t> link_of_;
};

}  // namespace loupe::hw
