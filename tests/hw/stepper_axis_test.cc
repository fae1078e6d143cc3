#include "hw/stepper_axis.h"

#include <gtest/gtest.h>

#include "core/units.h"

namespace loupe::hw {
namespace {

StepperAxisOptions translation(double backlash = 0, double scale_error = 0) {
  StepperAxisOptions o;
  o.name = "x";
  o.resolution = um_to_mm(1);
  o.max_speed = 1.0;  // mm/s
  o.lag_time_s = 0.02;
  o.backlash = backlash;
  o.scale_error = scale_error;
  o.min_position = -10;
  o.max_position = 10;
  return o;
}

// Advances until the axis stops; returns the simulated time it took.
double settle(StepperAxis& axis, double limit_s = 20) {
  double t = 0;
  while (axis.status().moving && t < limit_s) {
    axis.advance(0.001);
    t += 0.001;
  }
  return t;
}

TEST(StepperAxis, StepResponseReachesTheTargetExactlyAfterALaggedRamp) {
  StepperAxis axis(translation());
  axis.move_to(0.150);
  EXPECT_TRUE(axis.status().moving);
  axis.advance(0.010);
  // After 10 ms a pure ramp at 1 mm/s would be at 10 um; the first-order lag keeps it behind.
  EXPECT_GT(axis.motor_position(), 0.0);
  EXPECT_LT(axis.motor_position(), 0.010);
  const double t = settle(axis);
  EXPECT_DOUBLE_EQ(axis.status().position, 0.150);
  EXPECT_FALSE(axis.status().moving);
  EXPECT_GT(t, 0.150 / 1.0);  // cannot beat the speed limit
  EXPECT_LT(t, 0.5);
  EXPECT_NEAR(axis.true_position(), 0.150, 1e-12);
}

TEST(StepperAxis, TargetsAreQuantisedToTheResolution) {
  StepperAxis axis(translation());
  axis.move_to(0.1504);  // 150.4 um -> 150 um
  EXPECT_DOUBLE_EQ(axis.status().target, 0.150);
  StepperAxisOptions rz;
  rz.name = "rz";
  rz.kind = AxisKind::kRotation;
  rz.resolution = deg_to_rad(0.02);
  rz.max_speed = deg_to_rad(5);
  StepperAxis rot(rz);
  rot.move_to(deg_to_rad(0.531));  // -> 0.54 deg (27 steps of 0.02)
  EXPECT_NEAR(rad_to_deg(rot.status().target), 0.54, 1e-12);
}

TEST(StepperAxis, SpeedLimitHoldsAndCanBeLowered) {
  StepperAxis axis(translation());
  axis.set_speed(0.2);
  axis.move_to(1.0);
  double previous = axis.motor_position(), fastest = 0;
  for (int i = 0; i < 2000; ++i) {
    axis.advance(0.001);
    fastest = std::max(fastest, (axis.motor_position() - previous) / 0.001);
    previous = axis.motor_position();
  }
  EXPECT_LE(fastest, 0.2 + 1e-9);
  EXPECT_GT(fastest, 0.19);
  EXPECT_THROW(axis.set_speed(5.0), Error);
  EXPECT_THROW(axis.set_speed(0.0), Error);
}

TEST(StepperAxis, BacklashLosesMotionOnReversal) {
  const double b = um_to_mm(4);
  StepperAxis axis(translation(b));
  axis.move_to(0.100);
  settle(axis);
  const double forward = axis.true_position();
  EXPECT_NEAR(forward, 0.100 - b / 2, 1e-12);  // the load trails the motor by half the dead band
  // A reversal smaller than the dead band moves the motor but not the load.
  axis.move_to(0.098);
  settle(axis);
  EXPECT_DOUBLE_EQ(axis.status().position, 0.098);
  EXPECT_NEAR(axis.true_position(), forward, 1e-12);
  // Going on backwards, the load follows again, now half a band ahead of the motor.
  axis.move_to(0.050);
  settle(axis);
  EXPECT_NEAR(axis.true_position(), 0.050 + b / 2, 1e-12);
}

TEST(StepperAxis, ScaleErrorShowsOnlyInTheTruth) {
  StepperAxis axis(translation(0, 0.002));
  axis.move_to(1.0);
  settle(axis);
  EXPECT_DOUBLE_EQ(axis.status().position, 1.0);
  EXPECT_NEAR(axis.true_position(), 1.002, 1e-12);
}

TEST(StepperAxis, LimitSwitchStopsTheMotor) {
  StepperAxisOptions o = translation();
  o.max_position = 0.5;
  StepperAxis axis(o);
  axis.move_to(2.0);
  settle(axis);
  EXPECT_TRUE(axis.status().at_limit);
  EXPECT_NEAR(axis.status().position, 0.5, 1e-9);
  axis.move_to(0.2);  // moving away clears it
  EXPECT_FALSE(axis.status().at_limit);
}

TEST(StepperAxis, EmergencyStopHaltsAtOnce) {
  StepperAxis axis(translation());
  axis.move_to(1.0);
  axis.advance(0.2);
  axis.emergency_stop();
  const double where = axis.status().position;
  axis.advance(1.0);
  EXPECT_DOUBLE_EQ(axis.status().position, where);
  EXPECT_FALSE(axis.status().moving);
}

TEST(StepperAxis, BadOptionsNameTheAxis) {
  StepperAxisOptions o = translation();
  o.resolution = 0;
  try {
    StepperAxis axis(o);
    FAIL() << "accepted a zero resolution";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("axis 'x'"), std::string::npos);
  }
}

}  // namespace
}  // namespace loupe::hw
