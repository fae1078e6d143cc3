#include "hw/simulated_faults.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "hw/motion_layer.h"
#include "hw/stepper_axis.h"

namespace loupe::hw {
namespace {

StepperAxisOptions axis_options(std::shared_ptr<const AxisFaultHook> hook) {
  StepperAxisOptions o;
  o.name = "mx";
  o.resolution = 0.001;
  o.max_speed = 1.0;
  o.min_position = -10;
  o.max_position = 10;
  o.fault = std::move(hook);
  return o;
}

void run_for(StepperAxis& axis, double seconds) {
  for (double t = 0; t < seconds; t += 0.001) axis.advance(0.001);
}

TEST(SimulatedFaults, AStalledAxisStopsMovingButKeepsReportingTheMove) {
  SimulatedFaults faults;
  StepperAxis axis(axis_options(faults.axis_hook("mx")));
  axis.move_to(1.0);
  run_for(axis, 0.3);
  const double where = axis.status().position;
  EXPECT_GT(where, 0.05);
  faults.stall_axis("mx");
  run_for(axis, 2.0);
  const AxisStatus s = axis.status();
  EXPECT_TRUE(s.moving);                      // the controller still says it is moving
  EXPECT_NEAR(s.position, where, 0.002);      // but the encoder stays where it stalled
  EXPECT_DOUBLE_EQ(s.target, 1.0);
  EXPECT_FALSE(s.fault);                      // and nothing reports a fault
  EXPECT_EQ(faults.to_json()["stalled_axes"][0], "mx");
  // A stop ends the pending move: the axis then reports standing still.
  axis.stop();
  run_for(axis, 0.01);
  EXPECT_FALSE(axis.status().moving);
  // Freed, it moves again.
  faults.stall_axis("mx", false);
  axis.move_to(1.0);
  run_for(axis, 2.0);
  EXPECT_NEAR(axis.status().position, 1.0, 1e-9);
  EXPECT_FALSE(axis.status().moving);
}

TEST(SimulatedFaults, AnAxisWithoutAHookIsUnaffected) {
  StepperAxis axis(axis_options(nullptr));
  axis.move_to(0.2);
  run_for(axis, 1.0);
  EXPECT_NEAR(axis.status().position, 0.2, 1e-9);
}

TEST(SimulatedFaults, FrameDropsCountDownAndUnknownNamesAreRefused) {
  SimulatedFaults faults;
  auto cam = faults.camera_hook("C1");
  faults.axis_hook("rx");
  faults.drop_frames("C1", 2);
  EXPECT_EQ(cam->frames_to_drop, 2);
  EXPECT_EQ(faults.to_json()["frames_to_drop"]["C1"], 2);
  try {
    faults.drop_frames("C9", 1);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("C9"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("C1"), std::string::npos);  // lists the cameras it has
  }
  EXPECT_THROW(faults.drop_frames("C1", -1), Error);
  EXPECT_THROW(faults.stall_axis("mq"), Error);
  faults.stall_axis("rx");
  faults.clear();
  EXPECT_EQ(cam->frames_to_drop, 0);
  EXPECT_TRUE(faults.to_json()["stalled_axes"].empty());
}

}  // namespace
}  // namespace loupe::hw
