#pragma once
// A named camera: image size, pose and one of the two intrinsic models (pinhole or telecentric).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <variant>

#include "core/pinhole_camera.h"
#include "core/telecentric_camera.h"

namespace loupe {

class JsonNode;

struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;  // unit
};

struct Camera {
  std::string name;
  int width = 0;
  int height = 0;
  std::variant<PinholeIntrinsics, TelecentricIntrinsics> intrinsics;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  // Depth range rendered, along the camera's z axis (mm). Telecentric cameras may use near < 0.
  double near_mm = 1.0;
  double far_mm = 1000.0;

  bool is_pinhole() const { return std::holds_alternative<PinholeIntrinsics>(intrinsics); }
  const PinholeIntrinsics& pinhole() const { return std::get<PinholeIntrinsics>(intrinsics); }
  const TelecentricIntrinsics& telecentric() const {
    return std::get<TelecentricIntrinsics>(intrinsics);
  }

  Eigen::Vector2d project(const Eigen::Vector3d& point_in_world) const;
  // The viewing ray of a pixel, in world coordinates.
  Ray unproject(const Eigen::Vector2d& pixel) const;

  // Checks sizes, focal lengths and depth range; throws loupe::Error naming the camera.
  void validate() const;
};

// Reads one camera object of a scene or bench file (schema in docs/scene-format.md).
Camera camera_from_json(const JsonNode& node);

}  // namespace loupe
