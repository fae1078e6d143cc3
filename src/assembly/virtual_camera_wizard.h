#pragma once
// The calibration wizard's step 2: paper 002's virtual camera (eqs 9-12, step-wise alpha -> beta
// -> gamma) of the eye-in-hand camera, from the live view.
//
// The model's edges (virtual_calibration_pairs.h) are predicted through the camera as known so far
// (Zhang's intrinsics from step 1, the nominal pose moved by the stages; or the virtual camera saved
// before) and searched near their predictions in the last frame; the operator accepts or drops each
// pair, or makes one: click a model edge, then drag along its image edge, which snaps to the
// strongest edge within snap_px of the drag. Calibrate runs the step-wise stages (each one's
// residual and Psi shown) and the pose alone with Zhang's intrinsics held and the mounting
// tolerance as its prior (calib/pose_from_lines.h, what peg002's procedure uses), with how far
// the two put the feature points apart. The step-wise result is the one saved unless its focal
// lengths leave Zhang's by more than max_focal_change: the block's edges, seen nearly face on
// from afar, let the focal length trade against the distance (16 % and 10 mm on seed 1's bench),
// which would misplace everything at another depth; the held pose is saved then. Pairs whose
// residual exceeds 3 sigma are flagged; when the pairs cannot fix Psi (rank), it says how many
// more lines are needed. On the simulated bench the check points (paper 002 §VI.A(2)'s feature
// points and the hole centre) are compared with where the true camera images the true parts. Save
// writes the virtual camera into the calibration set, at the stages' initial positions (the
// overlay moves it with the stage that carries the camera).
// Worker-thread only; status() is the copy the window shows.
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "assembly/virtual_calibration_pairs.h"
#include "assembly/workstation_bench.h"
#include "calib/pose_from_lines.h"
#include "calib/virtual_calibration.h"

namespace loupe::assembly {

struct VirtualCameraWizardOptions {
  EdgePairSearchOptions search;
  double snap_px = 5.0;  // a drawn edge snaps to the strongest edge within this distance
  calib::VirtualCalibrationOptions calibration;
  // The prior of the pose with Zhang's intrinsics held: the camera's mounting tolerance.
  double rotation_sigma_deg = 0.1;
  double position_sigma_mm = 0.02;
  double flag_sigmas = 3.0;           // a pair whose residual exceeds this many sigma is flagged
  double max_residual_px = 5.0;       // rms of h (of the one saved) above which Save is refused, as peg002's
  double max_focal_change = 0.02;     // step-wise alpha_x, alpha_y against Zhang's fx, fy (Zhang's: < 0.6 % here)
  void check() const;                 // throws loupe::Error naming the bad option
};

struct VirtualPairShown {
  std::string edge;
  bool in_view = false, found = false, accepted = false, manual = false, flagged = false;
  std::array<Eigen::Vector2d, 2> predicted{};  // through the start camera (px)
  std::array<Eigen::Vector2d, 2> image{};      // the image edge (px), when found
  std::array<Eigen::Vector2d, 2> after{};      // the model edge through the calibrated camera, after a solve
  std::string why;                             // why no edge was found
  double offset_px = 0.0;
  std::optional<double> residual_px;           // rms of h after the solve (of the one saved)
};

struct VirtualStageShown {
  std::string name;
  int iterations = 0;
  double rms_before_px = 0, rms_after_px = 0;
  std::string psi;  // "E (0.45, -63.40, 42.38) mm, alpha 45.000 deg, ..., alpha_x 20106 px, ..."
};

struct VirtualCheckPoint {
  std::string name;
  double before_px = 0, stepwise_px = 0, held_px = 0;  // distance from the true image of the true point
  double saved_px = 0;  // of the one saved
};

struct VirtualSolveShown {
  std::vector<VirtualStageShown> stages;
  double stepwise_rms_px = 0;  // the result used
  std::string sigmas;          // the step-wise parameters' standard deviations
  double held_rms_px = 0;      // the pose with Zhang's intrinsics held, for comparison
  std::string held;            // "... eye moved (12.3, -4.5, 1.2) um and turned 0.1 deg from the start"
  double solutions_apart_px = 0;  // mean distance between the two at the feature points
  double focal_change = 0;        // step-wise against Zhang's, the larger of x and y (0.16: 16 %)
  bool saves_held = false;        // the held pose is the one saved (see max_focal_change)
  std::string choice;             // which is saved, and why
  double sigma_px = 0;  // the robust sigma of h that flags use
  int rank = 0, parameters = 0;
  std::string rank_note;  // "" when the pairs fix Psi, else "N more lines needed ..."
  bool ready = false;
  std::string reason;  // why Save is or is not offered
  std::vector<VirtualCheckPoint> check_points;  // simulated bench only
  std::optional<double> check_before_px, check_stepwise_px, check_held_px, check_saved_px;  // their averages
};

struct VirtualWizardStatus {
  std::string camera;
  std::string start;  // how the start camera is known
  std::string set_file;
  bool have_frame = false;
  std::vector<VirtualPairShown> pairs;
  int accepted = 0;
  int picked_edge = -1;  // the model edge a drag will pair, after a click on it
  std::optional<VirtualSolveShown> solve;
  std::string message;  // the last action's outcome for the operator
  std::string error;    // the last failure
  std::string saved;    // where the last save went
};

class VirtualCameraWizard {
 public:
  // Throws loupe::Error when the bench offers no model edges for `camera` (only paper 002's
  // eye-in-hand camera has them), or the calibration set has no intrinsics for it (step 1 first).
  VirtualCameraWizard(WorkstationBench& bench, const std::string& camera, const std::filesystem::path& set_file,
                      VirtualCameraWizardOptions options = {});

  const std::string& camera() const { return camera_; }
  // The camera's newest frame (CV_8UC1); the pairs are searched in the one there is when asked.
  void on_frame(const cv::Mat& grey);
  // Searches every model edge near its prediction: replaces the automatic pairs, keeps the ones
  // made by hand. Throws loupe::Error when no frame has come yet.
  void find_pairs();
  void set_accepted(std::size_t pair, bool on);
  // The model edge nearest to `pixel` (within 15 px of its prediction) is picked for the next drag;
  // returns false (nothing picked) when none is that near.
  bool pick_edge(const Eigen::Vector2d& pixel);
  // Pairs the picked edge with the image edge along the drag from p to q (snapped); throws
  // loupe::Error when none is picked or no edge lies within snap_px of the drag.
  void make_pair(const Eigen::Vector2d& p, const Eigen::Vector2d& q);
  // Calibrates from the accepted pairs; throws loupe::Error with the reason (too few pairs, ...).
  void solve();
  // Writes the last solve into the set; throws loupe::Error with the reason (nothing written).
  void save();
  VirtualWizardStatus status() const { return shown_; }

 private:
  struct Pair {
    EdgePairCandidate candidate;
    bool accepted = true;
    bool manual = false;
  };
  Camera start_camera() const;  // at the stages' present positions
  std::vector<ModelEdge> edges_now(const Camera& start) const;
  void show_pairs();

  WorkstationBench& bench_;
  std::string camera_;
  std::filesystem::path set_file_;
  VirtualCameraWizardOptions options_;
  PinholeIntrinsics zhang_;
  cv::Mat frame_;
  std::vector<Pair> pairs_;
  int picked_ = -1;
  std::optional<calib::VirtualCalibrationResult> stepwise_;
  std::optional<calib::PoseFromLinesResult> held_;
  std::vector<std::array<double, 2>> saved_h_;  // h of the one saved, per accepted pair
  std::optional<Camera> calibrated_;
  Eigen::Isometry3d nominal_at_solve_ = Eigen::Isometry3d::Identity();  // the nominal pose then
  VirtualWizardStatus shown_;
};

// The virtual camera entry at the stages' initial positions from one calibrated at their present
// ones: the camera moves with whatever moved its nominal pose (nominal_now against nominal_initial).
Eigen::Isometry3d cam_from_world_at_initial(const Eigen::Isometry3d& calibrated_now, const Eigen::Isometry3d& nominal_now,
                                            const Eigen::Isometry3d& nominal_initial);

}  // namespace loupe::assembly
