// The keyboard jog's image directions: a direction in a camera's frame becomes the stage travel
// that moves the load that way in the world, or a refusal naming why.
#include "assembly/view_jog.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace loupe::assembly {
namespace {

hw::StageConfig xyz_stage() {
  hw::StageConfig s;
  s.name = "carrier";
  const char* names[] = {"cx", "cy", "cz"};
  for (int i = 0; i < 3; ++i) {
    hw::AxisConfig a;
    a.drive.name = names[i];
    a.drive.kind = hw::AxisKind::kTranslation;
    a.direction = Eigen::Vector3d::Unit(i);
    s.axes.push_back(a);
  }
  return s;
}

// Looking down the world's -Z, image x along world +X, image y along world -Y.
Camera top_camera() {
  Camera c;
  c.name = "top";
  c.width = 100;
  c.height = 100;
  c.intrinsics = TelecentricIntrinsics{100, 100, 50, 50};
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  c.cam_from_world.linear() = r;
  return c;
}

double travel_of(const std::vector<std::pair<std::string, double>>& t, const std::string& axis) {
  for (const auto& [a, d] : t) {
    if (a == axis) return d;
  }
  return 0.0;
}

TEST(ViewJog, ImageDirectionsBecomeWorldTravel) {
  const auto right = stage_travel_for_view_direction(xyz_stage(), top_camera(), {1, 0, 0}, 0.01);
  EXPECT_NEAR(travel_of(right, "cx"), 0.01, 1e-12);
  EXPECT_NEAR(travel_of(right, "cy"), 0.0, 1e-12);
  const auto down = stage_travel_for_view_direction(xyz_stage(), top_camera(), {0, 1, 0}, 0.01);
  EXPECT_NEAR(travel_of(down, "cy"), -0.01, 1e-12);
  const auto away = stage_travel_for_view_direction(xyz_stage(), top_camera(), {0, 0, 1}, 0.1);
  EXPECT_NEAR(travel_of(away, "cz"), -0.1, 1e-12);
  // A camera turned 30 deg about its axis: both X and Y move, by the cosine and the sine.
  Camera turned = top_camera();
  turned.cam_from_world.linear() =
      Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix() * turned.cam_from_world.linear();
  const auto t = stage_travel_for_view_direction(xyz_stage(), turned, {1, 0, 0}, 0.01);
  EXPECT_NEAR(std::hypot(travel_of(t, "cx"), travel_of(t, "cy")), 0.01, 1e-12);
  EXPECT_NEAR(std::abs(travel_of(t, "cx")), 0.01 * std::cos(M_PI / 6), 1e-12);
}

TEST(ViewJog, RefusesWhatTheStageCannotDo) {
  hw::StageConfig only_x = xyz_stage();
  only_x.axes.resize(1);
  EXPECT_NO_THROW(stage_travel_for_view_direction(only_x, top_camera(), {1, 0, 0}, 0.01));
  try {
    stage_travel_for_view_direction(only_x, top_camera(), {0, 1, 0}, 0.01);
    FAIL() << "a stage of one X axis cannot move along the image's y";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot move"), std::string::npos) << e.what();
  }
  hw::StageConfig rotations = xyz_stage();
  for (auto& a : rotations.axes) a.drive.kind = hw::AxisKind::kRotation;
  EXPECT_THROW(stage_travel_for_view_direction(rotations, top_camera(), {1, 0, 0}, 0.01), Error);
}

}  // namespace
}  // namespace loupe::assembly
