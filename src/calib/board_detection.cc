#include "calib/board_detection.h"

#include <algorithm>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <utility>

#include "core/error.h"

namespace loupe::calib {
namespace {

const std::vector<std::pair<std::string, cv::aruco::PREDEFINED_DICTIONARY_NAME>>& dictionaries() {
  using namespace cv::aruco;
  static const std::vector<std::pair<std::string, PREDEFINED_DICTIONARY_NAME>> names = {
      {"DICT_4X4_50", DICT_4X4_50},           {"DICT_4X4_100", DICT_4X4_100},
      {"DICT_4X4_250", DICT_4X4_250},         {"DICT_4X4_1000", DICT_4X4_1000},
      {"DICT_5X5_50", DICT_5X5_50},           {"DICT_5X5_100", DICT_5X5_100},
      {"DICT_5X5_250", DICT_5X5_250},         {"DICT_5X5_1000", DICT_5X5_1000},
      {"DICT_6X6_50", DICT_6X6_50},           {"DICT_6X6_100", DICT_6X6_100},
      {"DICT_6X6_250", DICT_6X6_250},         {"DICT_6X6_1000", DICT_6X6_1000},
      {"DICT_7X7_50", DICT_7X7_50},           {"DICT_7X7_100", DICT_7X7_100},
      {"DICT_7X7_250", DICT_7X7_250},         {"DICT_7X7_1000", DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", DICT_ARUCO_ORIGINAL}, {"DICT_APRILTAG_16h5", DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", DICT_APRILTAG_25h9},   {"DICT_APRILTAG_36h10", DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", DICT_APRILTAG_36h11}};
  return names;
}

cv::aruco::PREDEFINED_DICTIONARY_NAME dictionary_id(const std::string& name) {
  const std::string full = name.rfind("DICT_", 0) == 0 ? name : "DICT_" + name;
  for (const auto& [n, id] : dictionaries()) {
    if (n == full) return id;
  }
  std::string known;
  for (const auto& entry : dictionaries()) known += (known.empty() ? "" : ", ") + entry.first;
  throw Error("board dictionary \"" + name + "\": unknown ArUco dictionary (known: " + known + ")");
}

cv::Ptr<cv::aruco::CharucoBoard> make_charuco_board(const BoardSpec& spec) {
  return cv::aruco::CharucoBoard::create(spec.size.width, spec.size.height, static_cast<float>(spec.square_mm),
                                         static_cast<float>(spec.marker_mm),
                                         cv::aruco::getPredefinedDictionary(dictionary_id(spec.dictionary)));
}

cv::Mat to_grey(const cv::Mat& image) {
  if (image.empty()) throw Error("board detection: empty image");
  if (image.depth() != CV_8U) throw Error("board detection: expected an 8-bit image");
  if (image.channels() == 1) return image;
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  } else {
    throw Error("board detection: expected 1, 3 or 4 channels, got " + std::to_string(image.channels()));
  }
  return grey;
}

// OpenCV's ChArUco corner refinement returns corners shifted by +0.5 px in u and v from
// OpenCV's own pixel convention (it shifts the points by -0.5 before cornerSubPix and +0.5 after,
// opencv_contrib PR 3024, 4.5.4; removed again by opencv PR 28380). Measured here on a rendered
// board: +0.50 px in both axes with 4.6. We take it back out.
#if CV_VERSION_MAJOR == 4 && (CV_VERSION_MINOR > 5 || (CV_VERSION_MINOR == 5 && CV_VERSION_REVISION >= 4)) && \
    CV_VERSION_MINOR <= 12
constexpr float kCharucoShiftPx = 0.5f;
#else
constexpr float kCharucoShiftPx = 0.0f;
#endif

std::string size_text(cv::Size s) { return std::to_string(s.width) + " x " + std::to_string(s.height); }

// A board given by its squares instead of its inner corners is the usual mistake: say which count.
std::string inner_note(const BoardSpec& spec) {
  return "; " + size_text(spec.size) + " counts inner corners, one fewer than the squares along each side: a " +
         size_text(spec.size) + " pattern has " + size_text(cv::Size(spec.size.width + 1, spec.size.height + 1)) +
         " squares";
}

BoardDetection detect_chessboard(const cv::Mat& grey, const BoardSpec& spec, const BoardDetectionOptions& o) {
  BoardDetection d;
  std::vector<cv::Point2f> corners;
  // The search image: shrunk when asked; corners found there are mapped back (pixel centres:
  // full = (small + 0.5) * scale - 0.5) and refined at full size.
  cv::Mat search = grey;
  double scale = 1.0;
  const int longer = std::max(grey.cols, grey.rows);
  if (o.find_max_side_px > 0 && longer > o.find_max_side_px) {
    scale = static_cast<double>(longer) / o.find_max_side_px;
    cv::resize(grey, search, cv::Size(), 1.0 / scale, 1.0 / scale, cv::INTER_AREA);
    scale = static_cast<double>(grey.cols) / search.cols;
  }
  auto to_full = [&] {
    if (scale == 1.0) return;
    for (auto& c : corners) {
      c.x = static_cast<float>((c.x + 0.5) * scale - 0.5);
      c.y = static_cast<float>((c.y + 0.5) * scale - 0.5);
    }
  };
  const cv::TermCriteria subpix(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, o.subpix_max_iterations,
                                o.subpix_epsilon_px);
  if (spec.detector == BoardDetector::kClassic) {
    const int flags = o.classic_flags >= 0
                          ? o.classic_flags
                          : cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK;
    if (!cv::findChessboardCorners(search, spec.size, corners, flags)) {
      d.failure_reason = "no " + size_text(spec.size) + " chessboard found (findChessboardCorners" + inner_note(spec) + ")";
      return d;
    }
    to_full();
    cv::cornerSubPix(grey, corners, cv::Size(o.subpix_half_window, o.subpix_half_window), cv::Size(-1, -1), subpix);
  } else {
    const int flags = o.sb_flags >= 0
                          ? o.sb_flags
                          : cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY;
    if (!cv::findChessboardCornersSB(search, spec.size, corners, flags)) {
      d.failure_reason = "no " + size_text(spec.size) + " chessboard found (findChessboardCornersSB" + inner_note(spec) + ")";
      return d;
    }
    if (scale != 1.0) {
      to_full();
      cv::cornerSubPix(grey, corners, cv::Size(o.subpix_half_window, o.subpix_half_window), cv::Size(-1, -1), subpix);
    }
  }
  const std::vector<cv::Point3f> object = spec.object_points();
  if (corners.size() != object.size()) {
    d.failure_reason = "detector returned " + std::to_string(corners.size()) + " corners, expected " +
                       std::to_string(object.size());
    return d;
  }
  d.found = true;
  d.image_points = std::move(corners);
  d.object_points = object;
  return d;
}

BoardDetection detect_charuco(const cv::Mat& grey, const BoardSpec& spec, const BoardDetectionOptions& o) {
  BoardDetection d;
  const cv::Ptr<cv::aruco::CharucoBoard> board = make_charuco_board(spec);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey, board->dictionary, marker_corners, marker_ids);
  if (marker_ids.empty()) {
    d.failure_reason = "no ArUco markers of " + spec.dictionary + " found (detectMarkers)";
    return d;
  }
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board, corners, ids, cv::noArray(),
                                       cv::noArray(), o.charuco_min_markers);
  if (static_cast<int>(ids.size()) < o.charuco_min_corners) {
    d.failure_reason = std::to_string(marker_ids.size()) + " markers found but only " + std::to_string(ids.size()) +
                       " ChArUco corners interpolated (need >= " + std::to_string(o.charuco_min_corners) + ")";
    return d;
  }
  const std::vector<cv::Point3f> object = spec.object_points();
  d.found = true;
  d.image_points = std::move(corners);
  for (cv::Point2f& p : d.image_points) p -= cv::Point2f(kCharucoShiftPx, kCharucoShiftPx);
  for (int id : ids) {
    if (id < 0 || id >= static_cast<int>(object.size())) {
      throw Error("ChArUco detection returned corner id " + std::to_string(id) + " outside the board");
    }
    d.object_points.push_back(object[static_cast<std::size_t>(id)]);
  }
  return d;
}

}  // namespace

BoardDetector parse_board_detector(const std::string& name) {
  if (name == "classic") return BoardDetector::kClassic;
  if (name == "sb") return BoardDetector::kSectorBased;
  if (name == "charuco") return BoardDetector::kCharuco;
  throw Error("detector \"" + name + "\": expected classic, sb or charuco");
}

std::string to_string(BoardDetector detector) {
  switch (detector) {
    case BoardDetector::kClassic: return "classic";
    case BoardDetector::kSectorBased: return "sb";
    case BoardDetector::kCharuco: return "charuco";
  }
  return "?";
}

void BoardSpec::check() const {
  if (!(square_mm > 0.0)) throw Error("board square size must be > 0 mm, got " + std::to_string(square_mm));
  if (detector == BoardDetector::kCharuco) {
    if (size.width < 2 || size.height < 2) {
      throw Error("ChArUco board must have at least 2 x 2 squares, got " + size_text(size));
    }
    if (!(marker_mm > 0.0) || marker_mm >= square_mm) {
      throw Error("ChArUco marker size must be > 0 and smaller than the square (" + std::to_string(square_mm) +
                  " mm), got " + std::to_string(marker_mm) + " mm");
    }
    const int markers = size.width * size.height / 2;
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(dictionary_id(dictionary));
    if (markers > dict->bytesList.rows) {
      throw Error("ChArUco board " + size_text(size) + " needs " + std::to_string(markers) + " markers, " +
                  dictionary + " has " + std::to_string(dict->bytesList.rows));
    }
  } else if (size.width < 2 || size.height < 2) {
    throw Error("chessboard must have at least 2 x 2 inner corners, got " + size_text(size));
  }
}

std::string BoardSpec::describe() const {
  if (detector == BoardDetector::kCharuco) {
    std::ostringstream s;
    s << size_text(size) << " ChArUco board (" << dictionary << ", squares " << square_mm << " mm, markers "
      << marker_mm << " mm)";
    return s.str();
  }
  std::ostringstream s;
  s << size_text(size) << " chessboard (squares " << square_mm << " mm)";
  return s.str();
}

std::vector<cv::Point3f> BoardSpec::object_points() const {
  check();
  if (detector == BoardDetector::kCharuco) return make_charuco_board(*this)->chessboardCorners;
  std::vector<cv::Point3f> points;
  points.reserve(static_cast<std::size_t>(size.area()));
  for (int row = 0; row < size.height; ++row) {
    for (int col = 0; col < size.width; ++col) {
      points.emplace_back(static_cast<float>(col * square_mm), static_cast<float>(row * square_mm), 0.0f);
    }
  }
  return points;
}

void BoardDetectionOptions::check() const {
  if (subpix_half_window < 1) throw Error("cornerSubPix half window must be >= 1 px");
  if (find_max_side_px < 0) throw Error("find_max_side_px must be >= 0 (0: full size)");
  if (subpix_max_iterations < 1) throw Error("cornerSubPix iterations must be >= 1");
  if (!(subpix_epsilon_px > 0.0)) throw Error("cornerSubPix epsilon must be > 0 px");
  if (charuco_min_markers < 1) throw Error("ChArUco minimum markers per corner must be >= 1");
  if (charuco_min_corners < 4) throw Error("ChArUco minimum corners per view must be >= 4");
}

std::string BoardDetectionOptions::describe(BoardDetector detector) const {
  std::ostringstream s;
  switch (detector) {
    case BoardDetector::kClassic:
      s << "findChessboardCorners + cornerSubPix (half window " << subpix_half_window << ", "
        << subpix_max_iterations << " iterations, eps " << subpix_epsilon_px << " px)";
      break;
    case BoardDetector::kSectorBased:
      s << "findChessboardCornersSB (flags " << (sb_flags >= 0 ? std::to_string(sb_flags)
                                                               : std::string("NORMALIZE_IMAGE|ACCURACY"))
        << ")";
      break;
    case BoardDetector::kCharuco:
      s << "detectMarkers + interpolateCornersCharuco (>= " << charuco_min_markers << " adjacent markers, >= "
        << charuco_min_corners << " corners a view)";
      break;
  }
  return s.str();
}

BoardDetection detect_board(const cv::Mat& image, const BoardSpec& spec, const BoardDetectionOptions& options) {
  spec.check();
  options.check();
  const cv::Mat grey = to_grey(image);
  if (spec.detector == BoardDetector::kCharuco) return detect_charuco(grey, spec, options);
  return detect_chessboard(grey, spec, options);
}

}  // namespace loupe::calib
