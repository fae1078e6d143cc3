#pragma once
// Step 1 of the calibration wizard for one camera: Zhang's intrinsics from live views of a board.
// Each frame is searched for the board (calib/board_detection), judged by the capture rule
// (calib/capture_rule: still, sharp, clear of the border, not tilted past the depth of field,
// different from every kept view) and kept or refused with the reason; the kept views give the
// coverage bars and the corner heat map (calib/board_coverage). The solve (OpenCV, seconds) is a
// pure function of the kept views, so the workstation runs it on its worker while the window goes
// on; its result carries the Calibrate light (calib/intrinsics_quality), the advice on what the
// views cannot fix, and the hold-out check. Saving writes the camera's entry into the calibration
// set only when the light is green, atomically, keeping every other entry; the OpenCV and ROS
// files go beside it.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/board_coverage.h"
#include "calib/board_detection.h"
#include "calib/capture_rule.h"
#include "calib/intrinsics_calibration.h"
#include "calib/intrinsics_quality.h"
#include "hw/frame.h"

namespace loupe::assembly {

struct IntrinsicsWizardOptions {
  calib::BoardSpec board;
  calib::BoardDetectionOptions detection;
  calib::CaptureRuleOptions capture;
  calib::IntrinsicsCalibrationOptions solve;
  calib::IntrinsicsQualityOptions quality;
  void check() const;  // throws loupe::Error naming the bad option
};

// The detection settings for a board whose squares image about square_px wide: found on a frame
// shrunk to 1024 px (a 5 MP frame costs the classic detector seconds), refined at full size with a
// cornerSubPix window of a third of a square, which averages the edges over many pixels.
calib::BoardDetectionOptions wizard_detection_options(double square_px);

struct WizardView {
  std::string name;  // "view 3 (t 12.4 s)"
  calib::CalibrationView view;
  calib::BoardViewParams params;
  double time_s = 0.0;
};

struct WizardFrame {
  calib::BoardDetection detection;
  calib::CaptureDecision decision;
  bool captured = false;
};

struct IntrinsicsSolve {
  calib::IntrinsicsRun run;
  calib::IntrinsicsQuality quality;
  std::vector<calib::IntrinsicsAdvice> advice;
  calib::CoverageBars coverage;
};

class IntrinsicsWizard {
 public:
  // Throws loupe::Error for bad options or an empty image size.
  IntrinsicsWizard(std::string camera, cv::Size image_size, IntrinsicsWizardOptions options);

  const std::string& camera() const { return camera_; }
  cv::Size image_size() const { return image_size_; }
  const IntrinsicsWizardOptions& options() const { return options_; }

  // One frame (8-bit grey, BGR or BGRA, of the camera's size): detection and the capture
  // decision; a capture keeps the view. force: the operator's manual capture.
  WizardFrame feed(const hw::Frame& frame, bool force = false);

  const std::vector<WizardView>& views() const { return views_; }
  // Drops a kept view (throws when out of range); undo() brings back the last one dropped.
  void drop(std::size_t index);
  bool undo();
  calib::CoverageBars coverage() const;
  cv::Mat heat_map() const;  // CV_32S kHeatMapCells x kHeatMapCells corner counts

  // The kept views as JSON (board, image size, every view's points and params), and back: an
  // unfinished calibration resumes where it stopped. restore() throws loupe::Error naming `where`
  // and the key when the JSON is malformed or for another board or image size, keeping the views.
  nlohmann::json views_json() const;
  void restore(const nlohmann::json& j, const std::string& where);

  void set_solve_options(const calib::IntrinsicsCalibrationOptions& solve);
  // Zhang on the kept views with the current solve options, and how good it is. Throws
  // loupe::Error with the reason for fewer than 3 views or a failed solve.
  IntrinsicsSolve solve() const;

 private:
  std::string camera_;
  cv::Size image_size_;
  IntrinsicsWizardOptions options_;
  calib::CaptureRule rule_;
  std::vector<WizardView> views_;
  std::vector<std::pair<std::size_t, WizardView>> dropped_;
  int captured_ = 0;
};

// Writes the solve's intrinsics as `camera`'s entry of the calibration set `set_file` (created
// when missing, every other entry kept) and beside it <camera>_intrinsics.yml (OpenCV's
// calibration-sample keys) and <camera>_camera_info.yaml (ROS). Refused, with the reason and
// nothing written, when the solve's light is not green, or when `set_file` exists but cannot be
// read (a good calibration is never overwritten by accident). Returns the files written.
std::vector<std::filesystem::path> save_intrinsics(const IntrinsicsSolve& solve, const std::string& camera,
                                                   const std::string& bench_name,
                                                   const std::filesystem::path& set_file);

}  // namespace loupe::assembly
