#pragma once
// The registration servo of paper 002 (§IV.B, eqs 16-19), generalised: every modality (points,
// contours, lines, on one or several cameras) contributes features, each one or two rows of
//   e = s_o - s*   (eq 17)   with   de/dt = L V   (eq 16),
// stacked into one system; each step applies V = -lambda pinv(W^1/2 L) W^1/2 e (eq 18, W the
// robust weights) to the model's pose, and the loop stops when e_av (eq 19) falls below the
// bound or the step becomes negligible. The twist convention is interaction_matrix.h's.
//
// One call of register_pose() registers one frame; RegistrationTracker runs it over frames,
// starting each from the last good pose and keeping that pose when a frame is lost.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "tracking/interaction_matrix.h"

namespace loupe::tracking {

// One row of the stacked system: residual e_i (px) and its interaction row L_i.
struct FeatureRow {
  double residual = 0.0;
  Matrix16 jacobian = Matrix16::Zero();
  double weight = 1.0;  // the modality's own confidence (>= 0); robust weights multiply it
  int feature = 0;      // rows of one feature (u and v of a point) share this index
};

struct LinearizationPoint {
  Eigen::Isometry3d world_from_model = Eigen::Isometry3d::Identity();
  Eigen::Vector3d centre_in_world = Eigen::Vector3d::Zero();  // rotation centre of the twist
  int iteration = 0;  // 0, 1, ...: lets a modality narrow its search as the servo converges
};

// A source of features, linearised at a pose. Implementations: PointModality (paper 002's point
// features), ContourModality, LineModality.
class RegistrationModality {
 public:
  virtual ~RegistrationModality() = default;
  virtual std::string name() const = 0;
  // Appends this modality's rows at `at`: interaction rows for twists about at.centre_in_world.
  // Feature indices start at 0 for each modality.
  virtual void linearize(const LinearizationPoint& at, std::vector<FeatureRow>& rows) = 0;
};

enum class RobustLoss { kNone, kHuber, kTukey };

struct RegistrationOptions {
  double gain = 1.0;             // lambda of eq (18); the paper uses 1
  double e_av_bound_px = 0.05;   // stop when e_av < this (eq 19's bound)
  int max_iterations = 30;
  // ... or when a step moves less than this and turns less than that (0.1 um at a 5 mm lever):
  // image noise keeps real features' e_av above any useful bound, so this is the usual stop.
  double min_step_mm = 1e-4;
  double min_step_rad = 2e-5;
  // ... or when two steps in a row move the inlier features by less than this (rms over their
  // rows of L V, px). A turn about a direction the features hardly see (a cylinder's roll, kept
  // just above rank_tolerance) can stay above min_step_rad while the image no longer changes:
  // CCD-3's rod ran all 30 iterations, moving by 0.02 px per step from the 6th on. 0: off.
  double min_image_step_px = 0.05;
  // Degrees of freedom solved for, in the world frame: (tx, ty, tz, rx, ry, rz). The paper's
  // case (eq 15) is the rod moving along Z_w only: {false, false, true, false, false, false}.
  std::array<bool, 6> dof{true, true, true, true, true, true};
  // Rotation centre in model coordinates (default: the model origin).
  Eigen::Vector3d rotation_centre_in_model = Eigen::Vector3d::Zero();
  RobustLoss loss = RobustLoss::kTukey;
  double robust_min_scale_px = 0.3;  // floor of the MAD-based scale of the robust loss
  // Eigenvalues of L^T W L below this fraction of the largest are treated as zero (pinv):
  // directions the features cannot see (a cylinder's roll) are left unchanged.
  double rank_tolerance = 1e-4;
  // Lost registration: fewer usable features, too large an error, too few inliers, or a pose
  // that ran away from the start.
  int min_features = 6;
  double lost_e_av_px = 3.0;
  double min_inlier_fraction = 0.25;
  double max_translation_mm = 2.0;
  double max_rotation_rad = 0.2;

  // Throws loupe::Error naming the first bad field.
  void check() const;
};

struct FeatureResidual {
  std::string modality;
  int feature = 0;
  double residual_px = 0.0;  // |e_i|: the distance for a line feature, the norm for a point
  double weight = 0.0;       // final weight (0: rejected as an outlier or by its modality)
};

struct RegistrationResult {
  Eigen::Isometry3d world_from_model = Eigen::Isometry3d::Identity();
  // Covariance of the twist (v mm, w rad) about the final pose: sigma^2 pinv(L^T W L), sigma^2
  // from the weighted residuals; zero rows/columns for the DOFs not solved or not observable.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double e_av_px = 0.0;  // eq (19) over the inlier features at the final pose
  int iterations = 0;
  bool converged = false;
  std::string stop_reason;  // "e_av below bound", "step below tolerance", "iteration limit", ...
  bool lost = false;
  std::string lost_reason;  // empty unless lost
  int feature_count = 0, inlier_count = 0;
  int rank = 0;  // observable DOFs
  std::vector<FeatureResidual> residuals;
  std::vector<double> e_av_history;  // e_av before each step
};

// Registers from `world_from_model_start`: the servo loop described above. Never throws for a
// lost registration (the result says why); throws loupe::Error for invalid options or no modality.
// first_iteration: the iteration the modalities are told at the first step (LinearizationPoint),
// > 0 when this run continues an earlier one from its pose (their searches stay as narrow as
// they had become); max_iterations counts this run's steps either way.
RegistrationResult register_pose(const std::vector<RegistrationModality*>& modalities,
                                 const Eigen::Isometry3d& world_from_model_start,
                                 const RegistrationOptions& options = {}, int first_iteration = 0);

// One servo update on its own (linearise every modality, robust weights, V of eq 18, applied):
// the unit of work register_pose() repeats, and what bench/registration_bench.cc times.
struct RegistrationUpdate {
  Eigen::Isometry3d world_from_model = Eigen::Isometry3d::Identity();  // after the step
  Vector6d twist = Vector6d::Zero();  // V applied (v mm, w rad, about the rotation centre)
  double e_av_px = 0.0;               // before the step
  int feature_count = 0, inlier_count = 0, rank = 0;
};
RegistrationUpdate registration_update(const std::vector<RegistrationModality*>& modalities,
                                       const Eigen::Isometry3d& world_from_model, int iteration,
                                       const RegistrationOptions& options = {});

// The tracking loop over frames: update the modalities with each new frame, then call track().
class RegistrationTracker {
 public:
  RegistrationTracker(const Eigen::Isometry3d& world_from_model_start, RegistrationOptions options = {});
  // One frame: registers from the last good pose; a lost frame leaves the pose unchanged.
  const RegistrationResult& track(const std::vector<RegistrationModality*>& modalities);
  const Eigen::Isometry3d& world_from_model() const { return world_from_model_; }
  const RegistrationResult& last() const { return last_; }
  int frames() const { return frames_; }
  int lost_frames() const { return lost_frames_; }

 private:
  Eigen::Isometry3d world_from_model_;
  RegistrationOptions options_;
  RegistrationResult last_;
  int frames_ = 0, lost_frames_ = 0;
};

// Paper 002's point features: known model points (model frame, mm) and their observed pixels s*.
class PointModality : public RegistrationModality {
 public:
  // Throws loupe::Error if the sizes differ or there is no point.
  PointModality(const Camera& camera, std::vector<Eigen::Vector3d> points_in_model,
                std::vector<Eigen::Vector2d> observed_pixels, std::string name = "points");
  std::string name() const override { return name_; }
  void linearize(const LinearizationPoint& at, std::vector<FeatureRow>& rows) override;
  // New observations for the next frame (same count; throws otherwise).
  void set_observed(std::vector<Eigen::Vector2d> observed_pixels);

 private:
  Camera camera_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<Eigen::Vector2d> observed_;
  std::string name_;
};

}  // namespace loupe::tracking
