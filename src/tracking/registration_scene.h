#pragma once
// Registers one model of a scene in one camera image through the contour modality: what
// `loupe register` does, and what a procedure does per frame. The model's pose in the scene is
// the start. Occlusion of the contour samples by the scene (the model itself included) comes
// from the ray caster at the current estimate (default), or from a depth render of the scene
// (one per round, never inside the servo loop); rounds repeat until the pose settles.
#include <opencv2/core.hpp>
#include <string>

#include "render/renderer.h"
#include "render/scene.h"
#include "tracking/contour_modality.h"
#include "tracking/registration_servo.h"

namespace loupe::tracking {

enum class Occlusion { kRayCast, kDepthRender, kNone };

struct SceneRegistrationOptions {
  Occlusion occlusion = Occlusion::kRayCast;
  VisibilityOptions ray_cast;
  ContourModelOptions contour_model;
  ContourModalityOptions contour;
  RegistrationOptions servo;
  DepthMapVisibilityOptions visibility;
  int max_rounds = 3;                 // occlusion updates (each followed by a servo run)
  double round_tolerance_mm = 0.001;  // stop when a round moves the model less than this
  void check() const;                 // throws loupe::Error naming a bad field
};

// `renderer` is needed for Occlusion::kDepthRender only (else it may be null). With kNone only
// the facing test decides which samples show (fine for a convex part seen alone, wrong where a
// part hides its own edges, like the rod's hole bottom). Throws loupe::Error naming the camera or model when the scene has no such one, or an image of
// the wrong size; a registration that fails is reported in the result (lost, lost_reason).
RegistrationResult register_scene_model(const Scene& scene, const std::string& camera_name,
                                        const std::string& model_name, const cv::Mat& image,
                                        Renderer* renderer, const SceneRegistrationOptions& options = {});

}  // namespace loupe::tracking
