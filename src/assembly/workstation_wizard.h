#pragma once
// The calibration wizard as the workstation runs it (step 1, the intrinsics, of one camera at a
// time): it feeds the camera's live frames to the IntrinsicsWizard, places the chessboard at the
// suggested poses on a simulated bench (one at a time, or each after the last was captured: Auto),
// solves on a thread of its own so that the feed goes on, and saves into the calibration set.
// Worker-thread only; status() is the copy the window shows.
#include <filesystem>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "assembly/calibration_target.h"
#include "assembly/imaged_board_calibration.h"
#include "assembly/intrinsics_wizard.h"
#include "assembly/workstation_bench.h"

namespace loupe::assembly {

struct WizardViewShown {
  std::string name;
  calib::BoardViewParams params;
  std::optional<double> rms_px;  // after a solve that used it
};

struct WizardSolveShown {
  bool ready = false;
  std::string reason;                  // the light's reason
  std::vector<std::string> criteria;   // "fx: 1.96 sigma = 0.41 % of fx (limit 5 %): pass", ...
  std::vector<std::pair<std::string, std::string>> advice;  // change, reason
  std::string options;                 // the flags used
  double fx = 0, fy = 0, cx = 0, cy = 0, sd_fx = 0, sd_fy = 0, sd_cx = 0, sd_cy = 0;
  std::vector<double> distortion, sd_distortion;
  double rms_px = 0;
  std::string hold_out;  // "max 0.21 px, RMS 0.08 px over the covered part" or why it was skipped
  // Residual vectors (measured - reprojected, px) of every view, at the measured points.
  std::vector<std::vector<std::pair<cv::Point2f, cv::Point2f>>> residuals;
};

struct WizardStatus {
  std::string camera;
  cv::Size image_size;
  std::string board;  // "16 x 9 chessboard (squares 0.25 mm)"
  bool can_place = false;  // a simulated bench holds the target itself
  int suggestion = -1, suggestions = 0;
  bool auto_place = false;
  // The last frame: the corners found (full-image px, empty when none) and the capture decision.
  std::vector<cv::Point2f> corners;
  std::string refusal;   // "moving", ... ; "" when captured
  std::string decision;  // the message for the operator
  std::uint64_t frames = 0;
  calib::CoverageBars coverage;
  cv::Mat heat_map;  // CV_32S 10 x 10
  std::vector<WizardViewShown> views;
  int selected_view = -1;  // whose residual vectors are shown
  bool solving = false;
  std::optional<WizardSolveShown> solve;
  std::string error;   // the last failure (a solve, a save)
  std::string saved;   // where the last save went
  std::string set_file;
};

class WorkstationWizard {
 public:
  // board: the operator's chessboard (inner corners, square); none: paper 002's chessboard model
  // scaled to the camera's field. Throws loupe::Error when the camera is not a pinhole camera of
  // the bench, the board is invalid, or the target model cannot be read.
  WorkstationWizard(WorkstationBench& bench, const std::string& camera, const std::filesystem::path& target_model,
                    const std::filesystem::path& set_file, const std::optional<calib::BoardSpec>& board = std::nullopt);
  ~WorkstationWizard();

  const std::string& camera() const { return wizard_.camera(); }
  void on_frame(const hw::Frame& frame);
  // Called every worker turn: picks up a finished solve.
  void poll();
  WizardStatus status() const;

  void place(int suggestion);  // simulated bench only
  void set_auto(bool on);
  void capture_next() { force_next_ = true; }
  void drop(std::size_t index);
  void undo();
  void select_view(int index);
  void solve();
  void apply_advice(std::size_t index);
  // Writes the last solve into the set; throws loupe::Error with the reason (nothing written).
  std::vector<std::filesystem::path> save();
  // Where the kept views wait between sessions: <set folder>/wizard/<camera>_views.json, written
  // after every change and removed by a save; opening the wizard again resumes from it.
  std::filesystem::path views_file() const;

 private:
  using Setup = BoardCalibrationSetup;
  static Setup setup_for(WorkstationBench& bench, const std::string& camera, const std::filesystem::path& target_model,
                         const std::optional<calib::BoardSpec>& board);
  WorkstationWizard(WorkstationBench& bench, const std::string& camera, Setup setup,
                    const std::filesystem::path& set_file);

  WorkstationBench& bench_;
  std::filesystem::path set_file_;
  std::optional<CalibrationTarget> target_;
  std::unique_ptr<SimulatedTargetHolder> holder_;
  std::vector<Eigen::Isometry3d> suggestions_;
  IntrinsicsWizard wizard_;
  int suggestion_ = -1;
  bool auto_ = false;
  bool force_next_ = false;
  // Auto: frames refused at the current pose for a reason waiting will not change (not "moving").
  int lasting_refusals_ = 0;
  static constexpr int kAutoSkipAfterRefusals = 4;
  std::vector<std::string> skipped_;
  // Moves Auto to the next suggested pose, or ends it after the last; `note` goes to the decision.
  void advance_auto(const std::string& note);
  WizardStatus shown_;
  std::future<IntrinsicsSolve> pending_;
  std::optional<IntrinsicsSolve> solved_;
  void keep_views();  // writes views_file()
};

}  // namespace loupe::assembly
