#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "core/camera.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace loupe {
namespace {

using ::testing::HasSubstr;

nlohmann::json pinhole_json() {
  return nlohmann::json::parse(R"({
    "name": "c1", "model": "pinhole", "width": 2448, "height": 2050,
    "K": [[5000, 0.5, 1224], [0, 5010, 1025], [0, 0, 1]],
    "distortion": [-0.1, 0.05, 0.001, -0.002],
    "cam_from_world": [[1, 0, 0, 1], [0, -1, 0, 2], [0, 0, -1, 150], [0, 0, 0, 1]],
    "near_mm": 10, "far_mm": 500})");
}

nlohmann::json telecentric_json() {
  return nlohmann::json::parse(R"({
    "name": "c2", "model": "telecentric", "width": 1000, "height": 800,
    "px_per_mm": [400, 410], "principal_point": [500, 400],
    "cam_from_world": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]})");
}

// camera_from_json on `j`, expecting a loupe::Error; returns its message.
std::string error_of(const nlohmann::json& j) {
  try {
    camera_from_json(JsonNode(j, "bench.json", "cameras[0]"));
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no loupe::Error for " << j.dump();
  return "";
}

TEST(CameraJsonTest, ReadsPinhole) {
  const nlohmann::json j = pinhole_json();
  const Camera cam = camera_from_json(JsonNode(j, "bench.json", "cameras[0]"));
  EXPECT_EQ(cam.name, "c1");
  EXPECT_EQ(cam.width, 2448);
  EXPECT_EQ(cam.height, 2050);
  ASSERT_TRUE(cam.is_pinhole());
  const PinholeIntrinsics& k = cam.pinhole();
  EXPECT_EQ(k.fx, 5000);
  EXPECT_EQ(k.s, 0.5);
  EXPECT_EQ(k.cx, 1224);
  EXPECT_EQ(k.fy, 5010);
  EXPECT_EQ(k.cy, 1025);
  EXPECT_EQ(k.distortion, (std::array<double, 5>{-0.1, 0.05, 0.001, -0.002, 0.0}));
  EXPECT_EQ(cam.cam_from_world.translation(), Eigen::Vector3d(1, 2, 150));
  EXPECT_EQ(cam.near_mm, 10);
  EXPECT_EQ(cam.far_mm, 500);
  EXPECT_NO_THROW(cam.validate());
  // Defaults for the optional keys.
  nlohmann::json d = pinhole_json();
  d.erase("near_mm");
  d.erase("far_mm");
  d.erase("distortion");
  const Camera c2 = camera_from_json(JsonNode(d, "bench.json", "cameras[0]"));
  EXPECT_EQ(c2.near_mm, 1.0);
  EXPECT_EQ(c2.far_mm, 1000.0);
  EXPECT_FALSE(c2.pinhole().has_distortion());
}

TEST(CameraJsonTest, ReadsTelecentric) {
  const nlohmann::json j = telecentric_json();
  const Camera cam = camera_from_json(JsonNode(j, "bench.json", "cameras[1]"));
  ASSERT_FALSE(cam.is_pinhole());
  EXPECT_EQ(cam.telecentric().sx, 400);
  EXPECT_EQ(cam.telecentric().sy, 410);
  EXPECT_EQ(cam.telecentric().cx, 500);
  EXPECT_EQ(cam.telecentric().cy, 400);
  EXPECT_EQ(cam.near_mm, -500);
  EXPECT_EQ(cam.far_mm, 500);
  EXPECT_EQ(cam.project({1, 1, 3}), Eigen::Vector2d(900, 810));
}

TEST(CameraJsonTest, UnknownModel) {
  nlohmann::json j = pinhole_json();
  j["model"] = "fisheye";
  const std::string msg = error_of(j);
  EXPECT_THAT(msg, HasSubstr("bench.json: cameras[0].model"));
  EXPECT_THAT(msg, HasSubstr("unknown camera model 'fisheye'"));
}

TEST(CameraJsonTest, BadK) {
  nlohmann::json j = pinhole_json();
  j["K"] = {{1, 2}, {3, 4}};
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].K: expected 3x3"));
  j["K"] = {{1000, 0, 320}, {0, 1000, 240}, {0, 0, 2}};
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].K: expected an upper-triangular K"));
  j["K"] = {{1000, 0, 320}, {5, 1000, 240}, {0, 0, 1}};
  EXPECT_THAT(error_of(j), HasSubstr("upper-triangular"));
  j["K"] = {{-1000, 0, 320}, {0, 1000, 240}, {0, 0, 1}};
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].K: fx and fy must be positive"));
  j["K"] = {{1000, 0, 320}, {0, 1000, "240"}, {0, 0, 1}};
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].K[1][2]: expected a number"));
  j = pinhole_json();
  j.erase("K");
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].K: missing required key"));
}

TEST(CameraJsonTest, NonRigidPose) {
  nlohmann::json j = pinhole_json();
  j["cam_from_world"] = {{1, 0.1, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].cam_from_world: expected a rigid transform"));
  j["cam_from_world"] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].cam_from_world: expected 4x4"));
}

TEST(CameraJsonTest, OtherInvalidFields) {
  nlohmann::json j = pinhole_json();
  j["distortion"] = {0.1, 0.2, 0.3};
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].distortion: expected [k1, k2, p1, p2]"));
  j = pinhole_json();
  j["width"] = 0;
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].width: must be positive"));
  j = pinhole_json();
  j["height"] = 10.5;
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].height: expected an integer"));
  j = pinhole_json();
  j["near_mm"] = -1;
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].near_mm: must be positive"));
  j = pinhole_json();
  j["far_mm"] = 5;
  EXPECT_THAT(error_of(j), HasSubstr("far_mm must be greater than near_mm"));
  j = telecentric_json();
  j["px_per_mm"] = {0, 400};
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].px_per_mm: must be non-zero"));
  j = telecentric_json();
  j["principal_point"] = {1, 2, 3};
  EXPECT_THAT(error_of(j), HasSubstr("cameras[0].principal_point: expected 2 numbers"));
}

}  // namespace
}  // namespace loupe
