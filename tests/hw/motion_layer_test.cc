#include "hw/motion_layer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/units.h"
#include "hw/stepper_axis.h"

namespace loupe::hw {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<StepperAxis> axis(const std::string& name, AxisKind kind = AxisKind::kTranslation) {
  StepperAxisOptions o;
  o.name = name;
  o.kind = kind;
  o.resolution = kind == AxisKind::kTranslation ? 0.001 : deg_to_rad(0.001);
  o.max_speed = kind == AxisKind::kTranslation ? 2.0 : deg_to_rad(10);
  o.min_position = -5;
  o.max_position = 5;
  return std::make_shared<StepperAxis>(o);
}

MotionLayer layer_with_x(std::shared_ptr<StepperAxis> x) {
  MotionLayer layer;
  AxisLimits limits;
  limits.soft_min = -1.0;
  limits.soft_max = 1.0;
  limits.max_step = 0.5;
  limits.max_speed = 1.0;
  layer.add_axis(std::move(x), limits);
  return layer;
}

std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const MotionRefused& e) {
    return e.what();
  }
  return "";
}

TEST(MotionLayer, PassesCommandsWithinTheLimits) {
  auto x = axis("x");
  MotionLayer layer = layer_with_x(x);
  layer.move_to("x", 0.3);
  layer.move_by("x", 0.2);
  EXPECT_DOUBLE_EQ(x->status().target, 0.5);
  layer.set_speed("x", 0.5);
  EXPECT_DOUBLE_EQ(x->speed(), 0.5);
}

TEST(MotionLayer, RefusalsSayWhy) {
  auto x = axis("x");
  MotionLayer layer = layer_with_x(x);
  EXPECT_THAT(refusal([&] { layer.move_to("x", 1.2); }), HasSubstr("outside the soft limits [-1, 1]"));
  EXPECT_THAT(refusal([&] { layer.move_by("x", 0.6); }), HasSubstr("exceeds the maximum 0.5 per command"));
  EXPECT_THAT(refusal([&] { layer.set_speed("x", 3); }), HasSubstr("outside (0, 1]"));
  EXPECT_THAT(refusal([&] { layer.move_to("y", 0); }), HasSubstr("no axis named 'y' (axes: x)"));
  EXPECT_DOUBLE_EQ(x->status().target, 0.0);  // nothing reached the axis
}

TEST(MotionLayer, EmergencyStopLatchesUntilReset) {
  auto x = axis("x");
  MotionLayer layer = layer_with_x(x);
  layer.move_to("x", 0.4);
  x->advance(0.05);
  layer.emergency_stop("operator");
  const double where = x->status().position;
  x->advance(1.0);
  EXPECT_DOUBLE_EQ(x->status().position, where);
  EXPECT_THAT(refusal([&] { layer.move_to("x", 0.1); }), HasSubstr("fault latched (emergency stop: operator)"));
  layer.reset();
  EXPECT_FALSE(layer.fault());
  layer.move_to("x", 0.1);
}

// An axis whose controller does not answer the stop (a serial port closed mid-move).
class DeafAxis : public Axis {
 public:
  std::string name() const override { return "deaf"; }
  AxisKind kind() const override { return AxisKind::kTranslation; }
  void move_to(double) override {}
  void stop() override { throw Error("axis 'deaf': no reply"); }
  void emergency_stop() override { throw Error("axis 'deaf': no reply"); }
  AxisStatus status() const override { return {}; }
};

TEST(MotionLayer, EmergencyStopStopsTheOtherAxesAndLatchesWhenOneDoesNotAnswer) {
  auto x = axis("x");
  MotionLayer layer;
  layer.add_axis(std::make_shared<DeafAxis>(), {});
  layer.add_axis(x, {});
  layer.move_to("x", 0.4);
  x->advance(0.05);
  layer.emergency_stop("operator");
  const double where = x->status().position;
  x->advance(1.0);
  EXPECT_DOUBLE_EQ(x->status().position, where) << "x stopped although 'deaf' failed first";
  ASSERT_TRUE(layer.fault());
  EXPECT_THAT(*layer.fault(), HasSubstr("emergency stop: operator"));
  EXPECT_THAT(*layer.fault(), HasSubstr("no reply"));
}

TEST(MotionLayer, PollLatchesALimitSwitch) {
  auto x = axis("x");
  MotionLayer layer;
  layer.add_axis(x, AxisLimits{});  // no soft limits: the hardware switch at 5 mm catches it
  layer.move_to("x", 6);
  for (int i = 0; i < 5000 && x->status().moving; ++i) x->advance(0.002);
  layer.poll();
  ASSERT_TRUE(layer.fault());
  EXPECT_THAT(*layer.fault(), HasSubstr("limit switch"));
  EXPECT_THAT(refusal([&] { layer.move_to("x", 1); }), HasSubstr("refused: fault latched"));
}

TEST(MotionLayer, ExternalFaultStopsEveryAxis) {
  auto x = axis("x");
  auto rz = axis("rz", AxisKind::kRotation);
  MotionLayer layer = layer_with_x(x);
  layer.add_axis(rz, AxisLimits{});
  layer.move_to("x", 0.5);
  layer.move_to("rz", deg_to_rad(2));
  EXPECT_TRUE(layer.any_moving());
  layer.report_fault("contact: peg against the rod face");
  for (int i = 0; i < 500; ++i) {
    x->advance(0.002);
    rz->advance(0.002);
  }
  EXPECT_FALSE(layer.any_moving());
  EXPECT_LT(x->status().position, 0.5);
  EXPECT_THAT(*layer.fault(), HasSubstr("contact"));
}

TEST(MotionLayer, DuplicateAxesAndBadLimitsAreRejected) {
  MotionLayer layer;
  layer.add_axis(axis("x"), AxisLimits{});
  EXPECT_THROW(layer.add_axis(axis("x"), AxisLimits{}), Error);
  AxisLimits bad;
  bad.soft_min = 1;
  bad.soft_max = 0;
  EXPECT_THROW(layer.add_axis(axis("y"), bad), Error);
}

TEST(MotionValue, ParsesUnitsForTheAxisKind) {
  EXPECT_DOUBLE_EQ(parse_motion_value("150um", AxisKind::kTranslation), 0.150);
  EXPECT_DOUBLE_EQ(parse_motion_value("-0.2 mm", AxisKind::kTranslation), -0.2);
  EXPECT_DOUBLE_EQ(parse_motion_value("0.5deg", AxisKind::kRotation), deg_to_rad(0.5));
  EXPECT_DOUBLE_EQ(parse_motion_value("0.01rad", AxisKind::kRotation), 0.01);
  EXPECT_THROW(parse_motion_value("0.5deg", AxisKind::kTranslation), Error);
  EXPECT_THROW(parse_motion_value("abc", AxisKind::kTranslation), Error);
  EXPECT_THROW(parse_motion_value("3", AxisKind::kRotation), Error);
}

}  // namespace
}  // namespace loupe::hw
