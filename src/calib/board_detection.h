#pragma once
// Calibration-board detection for Zhang's intrinsics (paper 002, §III.A): the image points of a
// chessboard (OpenCV's classic findChessboardCorners + cornerSubPix, or findChessboardCornersSB)
// or of a ChArUco board (opencv_contrib aruco: detectMarkers + interpolateCornersCharuco), paired
// with the board's object points in millimetres (board frame: x along the rows, y down the
// columns, z = 0 on the board). A view where the board is not found is not an exception: it comes
// back with found = false and the reason, so that callers list it instead of dropping it.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace loupe::calib {

enum class BoardDetector { kClassic, kSectorBased, kCharuco };

// "classic", "sb" or "charuco" (the command line's --detector); throws loupe::Error otherwise.
BoardDetector parse_board_detector(const std::string& name);
std::string to_string(BoardDetector detector);

struct BoardSpec {
  BoardDetector detector = BoardDetector::kClassic;
  // Chessboard: inner corners per row (width) and per column (height), OpenCV's patternSize.
  // ChArUco: squares in x and y (the board has (x-1) x (y-1) inner corners).
  cv::Size size{9, 6};
  double square_mm = 25.0;
  // ChArUco only: the side of the markers and the marker dictionary (an OpenCV name such as
  // "DICT_4X4_50"; the "DICT_" prefix is optional).
  double marker_mm = 0.0;
  std::string dictionary = "DICT_4X4_50";

  void check() const;  // throws loupe::Error naming the bad field
  // "9 x 6 chessboard" / "5 x 7 ChArUco board (DICT_4X4_50)", for messages and reports.
  std::string describe() const;
  // The object points of every corner (mm), in the detector's order (row-major for a chessboard,
  // ChArUco corner ids for a ChArUco board).
  std::vector<cv::Point3f> object_points() const;
};

struct BoardDetectionOptions {
  // Classic detector: findChessboardCorners flags (OpenCV's calibration sample uses
  // ADAPTIVE_THRESH | NORMALIZE_IMAGE | FAST_CHECK) and the cornerSubPix refinement, by default
  // the settings of the sample release that wrote left_intrinsics.yml: half window 11 (a 23 x 23
  // search window), 30 iterations, epsilon 0.1 px; with them that file is reproduced to 0.01 %.
  // (Today's sample uses epsilon 1e-4 px. Smaller windows give lower residuals on the sample's
  // 640 x 480 images, 0.18 px at 7, but a focal length 0.6 % lower: see the calibration docs.)
  int classic_flags = -1;  // -1: ADAPTIVE_THRESH | NORMALIZE_IMAGE | FAST_CHECK
  int subpix_half_window = 11;
  int subpix_max_iterations = 30;
  double subpix_epsilon_px = 0.1;
  // Chessboards: find the corners on a copy of the image shrunk so that its longer side is at most
  // this (0: at full size), then refine them with cornerSubPix at full size. A 5 MP microscope
  // frame takes findChessboardCorners seconds, and far longer where no board is complete.
  int find_max_side_px = 0;
  // Sector-based detector flags; -1: NORMALIZE_IMAGE | ACCURACY.
  int sb_flags = -1;
  // ChArUco: corners need this many adjacent markers, and a view this many corners.
  int charuco_min_markers = 2;
  int charuco_min_corners = 6;

  void check() const;
  // One line for reports: "findChessboardCorners + cornerSubPix (half window 11, 30 iterations,
  // eps 0.0001 px)".
  std::string describe(BoardDetector detector) const;
};

struct BoardDetection {
  bool found = false;
  std::string failure_reason;  // empty when found
  std::vector<cv::Point2f> image_points;   // px, OpenCV's pixel convention
  std::vector<cv::Point3f> object_points;  // mm, board frame, paired with image_points
};

// Detects the board in an 8-bit grey or BGR image. Throws loupe::Error only for bad arguments
// (an empty image, an invalid spec); a board that is not there is a BoardDetection with a reason.
BoardDetection detect_board(const cv::Mat& image, const BoardSpec& spec,
                            const BoardDetectionOptions& options = {});

}  // namespace loupe::calib
