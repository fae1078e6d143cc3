#pragma once
// Registers one model of a scene in one camera image, or in several cameras' images at once,
// through the contour modality: what `loupe register` does, and what a procedure does per frame.
// The model's pose in the scene is the start. Occlusion of the contour samples by the scene (the model itself included) comes
// from the ray caster at the current estimate (default), or from a depth render of the scene
// (one per round, never inside the servo loop); rounds repeat until the pose settles, each
// continuing the last (the contour searches stay as narrow as they had become).
#include <opencv2/core.hpp>
#include <string>
#include <vector>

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

// One camera's image for a registration in several cameras: `camera` names a scene camera (as
// calibrated), `image` is its frame.
struct RegistrationView {
  std::string camera;
  cv::Mat image;
};

// One pose from every view together: each view's contour features, through its own camera, are
// stacked in one servo, and occlusion is tested per view as above. A camera looking 45 deg down
// fixes a point's position across its view but hardly its depth; a second camera from the side
// fixes that (paper 002's CCD-3 with the eye-to-hand CCD-2 and CCD-1: the rod's hole 40-220 um
// off along CCD-3's ray alone, within 5 um with the three; tests/tracking/gl). The modalities are
// named "MODEL contour in CAMERA" (their residuals say which camera). With one view this is
// register_scene_model. Throws loupe::Error for no views, a camera named twice, or as above.
RegistrationResult register_scene_model_in_views(const Scene& scene, const std::vector<RegistrationView>& views,
                                                 const std::string& model_name, Renderer* renderer,
                                                 const SceneRegistrationOptions& options = {});

}  // namespace loupe::tracking
