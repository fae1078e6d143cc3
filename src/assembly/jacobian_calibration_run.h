#pragma once
// The image-Jacobian calibration run of paper 000 (§II.A, §V.B; method of its ref. [13]): commands
// single-axis increments through the motion layer (several per axis, both directions, so that
// backlash is seen), measures B's features after each (paper000_features.h) and estimates
//   J1 from the rotation platform's moves: line angles in C1 (L_br, L_pr, L_qr), C2, C3 (L_ib4,5);
//   J2 from the manipulator's moves: the centroid of B's lever corners P_r, Q_r in C1;
//   J3 from the manipulator's moves: B's silhouette-tip corners (L_ib4 x L_ib_tip, L_ib5 x L_ib_tip,
//      averaged) in C2 and C3,
// with calib/image_jacobians.h. The first measurement locates B in each camera
// (prediction_shift.h: the bench file's camera poses are off by tens of pixels); every later
// search uses the nominal prediction shifted by that camera's shift. Then, optionally, the validation of §V.B: turn 1 deg about X and
// move 150 um along X, and recover both from the images with inv(J1) and pinv(J3).
//
// A step-able procedure (assembly/procedure.h): each step() commands one move, or polls a moving
// stage (waiting a short bench time), or measures. The moves of each axis are: k times +step,
// then k times -step (back to the start); the first move of an axis and the first after a
// reversal lose part of their travel to backlash, so they are measured but kept out of the fit,
// and their residuals give the backlash estimate. Before each validation move the axis is
// approached from the move's direction (an unmeasured take-up move back and forth).
//
// J1 is calibrated on whatever part the rotation platform carries (the bench file says; paper
// 000's platform carries A, assets/benches/paper000.json's carries B): its lines are the ones
// measured. The features are always B's, which both stages of that bench carry.
#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "assembly/paper000_features.h"
#include "assembly/prediction_shift.h"
#include "assembly/procedure.h"
#include "calib/calibration_set.h"
#include "calib/image_jacobians.h"
#include "core/units.h"
#include "hw/bench.h"
#include "hw/bench_config.h"

namespace loupe::assembly {

struct JacobianCalibrationOptions {
  double rotation_step_rad = deg_to_rad(1.0);  // line angles are good to ~0.03 deg: steps well above that
  double translation_step_mm = 0.1;
  int moves_per_direction = 3;           // k; >= 2 (the first of each run is not fitted)
  double poll_s = 0.02;                  // bench time waited per step while a stage moves
  double move_timeout_s = 30.0;          // bench time a move may take
  bool validate = true;                  // §V.B after the calibration
  double validation_rotation_rad = deg_to_rad(1.0);   // about the platform's first axis (X)
  double validation_translation_mm = 0.150;           // along the manipulator's first axis (X)
  double take_up_rad = deg_to_rad(0.1), take_up_mm = 0.02;
  calib::JacobianEstimateOptions estimator;
  Paper000Geometry geometry;
  FeatureMeasureOptions features;
  ShiftSearchOptions shift_search;       // the first look at each camera (prediction_shift.h)
  void check() const;  // throws loupe::Error naming the bad option
};

struct JacobianValidation {
  double commanded = 0.0;                            // rad (rotation) or mm (translation)
  Eigen::VectorXd feature_change;                    // measured (rad or px)
  Eigen::Vector3d recovered = Eigen::Vector3d::Zero();  // inv(J1) or pinv(J3) of it
};

// Does an axis move the images the way the bench file says? The cosine between its fitted
// Jacobian column and the one the nominal geometry predicts: near 1 when it does, negative for an
// axis whose direction is reversed (wiring, a controller's sign, the bench file).
struct AxisSignCheck {
  std::string axis;
  bool rotation = false;
  double cosine = 0.0;
  bool agrees = false;
  std::string note;  // why it could not be checked
};

struct JacobianCalibrationResult {
  std::vector<std::string> rotation_axes, translation_axes;  // platform, manipulator axis names
  Eigen::Matrix3d j1 = Eigen::Matrix3d::Zero();              // rad/rad
  Eigen::Matrix<double, 2, 3> j2 = Eigen::Matrix<double, 2, 3>::Zero();  // px/mm
  Eigen::Matrix<double, 4, 3> j3 = Eigen::Matrix<double, 4, 3>::Zero();  // px/mm
  calib::JacobianEstimate j1_fit, j2_fit, j3_fit;
  std::vector<calib::JacobianSample> rotation_samples, translation_samples;
  // Lost motion on reversal, per axis, from the reversal samples through the fitted J (rad, mm).
  Eigen::Vector3d backlash_rotation_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d backlash_translation_mm = Eigen::Vector3d::Zero();
  // Eq (4), (5) from J3 and J2 (calib/optical_axes.h), when defined; V' oriented as
  // tracking/feature_lines_000.h needs it. Empty when eq (4)'s [A, B, 1] form does not exist.
  std::optional<Eigen::Vector3d> v2, v3;
  std::optional<Eigen::Vector2d> v2_prime, v3_prime;
  std::string optical_axis_note;  // why v2/v3 are missing, if they are
  std::optional<JacobianValidation> rotation_check, translation_check;
  int moves = 0, frames = 0;
  // Per camera, how far its image of B lay from the nominal prediction at the first look (px).
  std::map<std::string, PredictionShift> shifts;
  std::vector<std::string> lines_not_found;  // "L_b1 (C1) at move 3: ...", every miss listed
  std::vector<AxisSignCheck> sign_checks;    // per axis, after the fit
};

// The calibration set's entry for a run's result (the matrices, their fits' residuals and sample
// counts, the optical axes where defined).
calib::ImageJacobiansEntry jacobians_entry(const JacobianCalibrationResult& result);
// Condition numbers (largest / smallest singular value) of J1 and J3: how well the image changes
// pin down each axis's move (1: evenly; large: an axis the cameras hardly see).
struct JacobianConditioning {
  double j1 = 0.0, j3 = 0.0;
};
JacobianConditioning jacobian_conditioning(const JacobianCalibrationResult& result);

class JacobianCalibrationRun : public Procedure {
 public:
  // Uses the bench's rotation platform and manipulator (Bench::stage), three axes each, and the
  // cameras of options.geometry. Throws loupe::Error when the bench lacks them.
  JacobianCalibrationRun(hw::Bench& bench, const hw::BenchConfig& config, JacobianCalibrationOptions options = {});

  std::string name() const override { return "jacobian calibration"; }
  // Measured moves, planned and done (for a progress bar).
  int total_measurements() const;
  int measurements_done() const { return measurements_; }
  // Throws loupe::Error unless the run succeeded.
  const JacobianCalibrationResult& result() const;
  // What it has so far (the samples measured, the axes), for a live plot while it runs.
  const JacobianCalibrationResult& progress() const { return result_; }

 protected:
  void do_step() override;
  void on_stop() override;

 private:
  enum class Purpose { kRotationSample, kTranslationSample, kRotationCheck, kTranslationCheck, kTakeUp };
  struct Move {
    std::string axis;
    int index = 0;  // within its group (0..2)
    double delta = 0.0;
    Purpose purpose = Purpose::kTakeUp;
    bool after_reversal = false;
    bool measure_after = true;   // take-up moves are not measured, except before a check
    bool first_of_axis = false;  // the axis's history before it is unknown
  };
  using Lines = std::map<std::string, Line2d>;
  struct Measurement {
    Lines lines;                         // found lines by name
    std::vector<std::string> not_found;  // the searches that failed, with their reasons
  };
  // The features each kind of move changes, from the lines before and after it: J1's line
  // angles (rad) in C1, C2, C3; J2's lever corners in C1 and J3's tip corners in C2, C3 (px).
  Eigen::Vector3d rotation_features(const Lines& before, const Lines& after) const;
  Eigen::Matrix<double, 6, 1> translation_features(const Lines& before, const Lines& after) const;
  void build_plan();
  Measurement measure();
  void record(const Move& move, const Measurement& before, const Measurement& after);
  void finish_estimates();

  hw::Bench& bench_;
  const hw::BenchConfig& config_;
  JacobianCalibrationOptions options_;
  std::vector<std::string> rot_axes_, trans_axes_;
  std::vector<Move> plan_;
  std::size_t next_ = 0;
  bool moving_ = false;
  double waited_s_ = 0.0;
  bool have_reference_ = false;
  Measurement previous_;
  std::map<std::string, double> travel_;
  int measurements_ = 0;
  JacobianCalibrationResult result_;
};

// The angle features (C1, C2, C3) and point features that the run differences, from found lines:
// exposed for tests and the pose-estimation integration. Names as paper000_features.h.
// Mean wrapped angle change over the lines of `names` found in both; throws if none is.
double mean_angle_change(const std::map<std::string, Line2d>& before, const std::map<std::string, Line2d>& after,
                         const std::vector<std::string>& names, const std::string& what);

}  // namespace loupe::assembly
