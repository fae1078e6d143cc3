#pragma once
// A scene: placed models, cameras, lights and a background. Read from JSON (docs/scene-format.md).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "render/model.h"

namespace loupe {

struct SceneModel {
  std::string name;
  std::shared_ptr<const Model> model;
  Eigen::Isometry3d world_from_model = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Vector3f> color = std::nullopt;  // overrides every part's colour when set
  bool visible = true;
};

struct DirectionalLight {
  Eigen::Vector3d direction_in_world{0, 0, -1};  // the direction the light travels
  Eigen::Vector3f color{1, 1, 1};                // linear RGB, may exceed 1 for intensity
};

// The renderer's limit (shaders/mesh.frag loops over this many lights).
inline constexpr int kMaxLights = 4;

struct Scene {
  std::vector<SceneModel> models;
  std::vector<Camera> cameras;
  std::vector<DirectionalLight> lights;
  Eigen::Vector3f background{0.08f, 0.08f, 0.1f};
  Eigen::Vector3f ambient{0.25f, 0.25f, 0.25f};
  // Datums ("model/datum") the overlay labels with their coordinates.
  std::vector<std::string> annotations;

  // The background as an 8-bit BGR colour (OpenCV's channel order).
  cv::Scalar background_bgr() const {
    return {background.z() * 255.0, background.y() * 255.0, background.x() * 255.0};
  }

  bool has_camera(const std::string& name) const;
  bool has_model(const std::string& name) const;
  // Throws loupe::Error listing the names available when there is no such camera / model.
  const Camera& camera(const std::string& name) const;
  SceneModel& model(const std::string& name);
  const SceneModel& model(const std::string& name) const;

  // The default lights when a scene names none: a key light from above the cameras and a fill.
  static std::vector<DirectionalLight> default_lights();
};

class JsonNode;

// The string at `node`, checked to name a model (camera) of the scene; errors name the key.
std::string scene_model_name(const JsonNode& node, const Scene& scene);
std::string scene_camera_name(const JsonNode& node, const Scene& scene);

// Parses a scene file; model paths are relative to the scene file. Errors name the key path.
Scene load_scene(const std::filesystem::path& file);

// Part ids as the renderer assigns them: 1 + the running index over the visible scene models'
// parts in scene order (0 is background). names[id] = "model/part".
std::vector<std::string> part_id_names(const Scene& scene);

}  // namespace loupe
