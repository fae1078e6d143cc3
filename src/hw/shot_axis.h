#pragma once
// One axis (channel 1 or 2) of a SIGMA KOKI SHOT controller as an hw::Axis. Positions are mm or
// rad, converted to controller pulses with the axis's pulses per unit; the two axes of one
// controller share it.
#include <memory>
#include <optional>
#include <string>

#include "hw/axis.h"
#include "hw/shot_controller.h"

namespace loupe::hw {

struct ShotAxisConfig {
  std::string name;           // e.g. "stage_x"; names the axis in errors
  int channel = 1;            // 1 or 2
  AxisKind kind = AxisKind::kTranslation;
  double pulses_per_unit = 0;  // pulses per mm (translation) or per rad (rotation)

  // From the configuration's units: pulses per micrometre (translation) or per degree (rotation).
  static ShotAxisConfig translation(std::string name, int channel, double pulses_per_um);
  static ShotAxisConfig rotation(std::string name, int channel, double pulses_per_deg);

  // Throws loupe::Error naming the axis when the channel or the scale is unusable.
  void check() const;
};

class ShotAxis : public Axis {
 public:
  ShotAxis(std::shared_ptr<ShotController> controller, ShotAxisConfig config);

  std::string name() const override { return config_.name; }
  AxisKind kind() const override { return config_.kind; }
  const ShotAxisConfig& config() const { return config_; }

  // A move to the nearest whole pulse (A: then G:).
  void move_to(double position) override;
  void stop() override;            // L:<channel>
  void emergency_stop() override;  // L:E: stops both axes of the controller (this axis forgets its target)
  // One Q: exchange. `moving` is the controller's busy flag, which covers both of its axes;
  // `target` the last commanded position (the position itself before any and after a stop).
  // Throws loupe::Error naming the axis when the controller does not answer properly.
  AxisStatus status() const override;

  std::int64_t to_pulses(double position) const;
  double from_pulses(std::int64_t pulses) const;

 private:
  std::shared_ptr<ShotController> controller_;
  ShotAxisConfig config_;
  // The last commanded position; none before the first move and after a stop, when the axis's
  // target is where it is (a controller found at 3 mm is not told to go back to 0 by move_by).
  std::optional<double> target_;
};

}  // namespace loupe::hw
