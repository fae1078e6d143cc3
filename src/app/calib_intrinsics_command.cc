// `loupe calib intrinsics`: Zhang's camera intrinsics (paper 002, §III.A) through OpenCV, from
// images of a chessboard / ChArUco board or from given correspondences, written as OpenCV
// calibration-sample YAML with an optional report folder. Views where the board is not found are
// listed with the reason (stderr, the YAML and the report), never dropped silently.
#include <glob.h>

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "app/commands.h"
#include "calib/board_detection.h"
#include "calib/intrinsics_calibration.h"
#include "calib/intrinsics_file.h"
#include "calib/intrinsics_points_file.h"
#include "calib/intrinsics_report.h"
#include "core/error.h"
#include "core/log.h"
#include "core/progress.h"

namespace loupe::app {
namespace {

struct IntrinsicsArgs {
  std::vector<std::string> images;
  std::string board, points, out, report, detector = "classic", dictionary = "DICT_4X4_50";
  double square_mm = 0, marker_mm = 0, aspect_ratio = 1.0;
  bool fix_aspect = false, zero_tangent = false, fix_principal_point = false;
  int radial_terms = 3, subpix_window = 11, hold_out_grid_px = 8;
  CLI::Option *images_opt = nullptr, *points_opt = nullptr, *board_opt = nullptr, *square_opt = nullptr,
              *marker_opt = nullptr, *aspect_opt = nullptr;
};

cv::Size parse_board(const std::string& text) {
  int w = 0, h = 0;
  char x = 0, tail = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &tail) != 3 || (x != 'x' && x != 'X') || w <= 0 || h <= 0) {
    throw Error("--board \"" + text + "\": expected WIDTHxHEIGHT, e.g. 9x6");
  }
  return {w, h};
}

std::vector<std::string> expand_images(const std::vector<std::string>& patterns) {
  std::vector<std::string> files;
  for (const std::string& pattern : patterns) {
    glob_t g{};
    const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
    if (rc == GLOB_NOMATCH || (rc == 0 && g.gl_pathc == 0)) {
      globfree(&g);
      throw Error("--images \"" + pattern + "\": no such file (the pattern matches nothing)");
    }
    if (rc != 0) {
      globfree(&g);
      throw Error("--images \"" + pattern + "\": cannot expand the pattern");
    }
    std::vector<std::string> matched(g.gl_pathv, g.gl_pathv + g.gl_pathc);
    globfree(&g);
    std::sort(matched.begin(), matched.end());
    files.insert(files.end(), matched.begin(), matched.end());
  }
  return files;
}

calib::IntrinsicsCalibrationOptions calibration_options(const IntrinsicsArgs& a) {
  if (a.aspect_opt->count() > 0 && !a.fix_aspect) throw Error("--aspect-ratio needs --fix-aspect");
  calib::IntrinsicsCalibrationOptions o;
  o.fix_aspect = a.fix_aspect;
  o.aspect_ratio = a.aspect_ratio;
  o.zero_tangent = a.zero_tangent;
  o.fix_principal_point = a.fix_principal_point;
  o.radial_terms = a.radial_terms;
  o.check();
  return o;
}

// Detects the board in every image, with progress; failures are listed in run.failed_views.
cv::Mat detect_views(const IntrinsicsArgs& a, calib::IntrinsicsRun& run, cv::Size& image_size) {
  if (a.board_opt->count() == 0) throw Error("--images needs --board WIDTHxHEIGHT");
  if (a.square_opt->count() == 0) throw Error("--images needs --square-mm");
  calib::BoardSpec spec;
  spec.detector = calib::parse_board_detector(a.detector);
  spec.size = parse_board(a.board);
  spec.square_mm = a.square_mm;
  if (spec.detector == calib::BoardDetector::kCharuco) {
    if (a.marker_opt->count() == 0) throw Error("--detector charuco needs --marker-mm");
    spec.marker_mm = a.marker_mm;
    spec.dictionary = a.dictionary;
  } else if (a.marker_opt->count() > 0) {
    throw Error("--marker-mm is for --detector charuco only");
  }
  spec.check();
  calib::BoardDetectionOptions detection;
  detection.subpix_half_window = a.subpix_window;
  detection.check();
  run.source = spec.describe();
  run.detection = detection.describe(spec.detector);
  run.board_size = spec.size;
  run.square_mm = spec.square_mm;

  const std::vector<std::string> files = expand_images(a.images);
  cv::Mat background;
  ProgressBar progress("detecting " + spec.describe(), static_cast<int>(files.size()));
  for (const std::string& file : files) {
    const cv::Mat image = cv::imread(file, cv::IMREAD_GRAYSCALE);
    std::string reason;
    if (image.empty()) {
      reason = "cannot read the image";
    } else {
      calib::BoardDetection d = calib::detect_board(image, spec, detection);
      if (!d.found) {
        reason = d.failure_reason;
      } else if (!image_size.empty() && image.size() != image_size) {
        // The first image with the board found sets the size: one camera, one resolution.
        reason = "image is " + std::to_string(image.cols) + " x " + std::to_string(image.rows) +
                 ", the first calibration view " + std::to_string(image_size.width) + " x " +
                 std::to_string(image_size.height);
      } else {
        if (image_size.empty()) image_size = image.size();
        if (background.empty()) background = image;
        run.views.push_back({file, std::move(d.object_points), std::move(d.image_points)});
      }
    }
    if (!reason.empty()) {
      run.failed_views.push_back({file, reason});
      LOUPE_LOG(kWarn, file << ": view not used: " << reason);
    }
    progress.advance(1, std::filesystem::path(file).filename().string());
  }
  progress.finish();
  if (run.views.empty()) {
    throw Error("--images: the board was found in none of the " + std::to_string(files.size()) +
                " images (reasons above)");
  }
  return background;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

void print_summary(const calib::IntrinsicsRun& run) {
  const calib::IntrinsicsCalibration& c = run.calibration;
  std::cout << "views: " << run.views.size() << " used, " << run.failed_views.size() << " failed\n";
  for (const calib::FailedView& f : run.failed_views) std::cout << "  failed: " << f.name << ": " << f.reason << '\n';
  std::cout << "flags: " << c.flags << " (" << run.options.describe_flags() << ")\n";
  std::cout << "fx " << fixed(c.camera_matrix(0, 0), 4) << " +- " << fixed(c.std_deviations.fx, 4) << "  fy "
            << fixed(c.camera_matrix(1, 1), 4) << " +- " << fixed(c.std_deviations.fy, 4) << "  cx "
            << fixed(c.camera_matrix(0, 2), 4) << " +- " << fixed(c.std_deviations.cx, 4) << "  cy "
            << fixed(c.camera_matrix(1, 2), 4) << " +- " << fixed(c.std_deviations.cy, 4) << " px\n";
  std::cout << "distortion:";
  for (double d : c.distortion) std::cout << ' ' << d;
  std::cout << '\n';
  std::cout << "avg reprojection error: " << fixed(c.rms_px, 4) << " px\n";
  if (run.hold_out) {
    std::cout << "hold-out (even vs odd views): max " << fixed(run.hold_out->max_px, 4) << " px, RMS "
              << fixed(run.hold_out->rms_px, 4) << " px between the two models' projections over the image; max "
              << fixed(run.hold_out->covered_max_px, 4) << " px, RMS " << fixed(run.hold_out->covered_rms_px, 4)
              << " px where the boards were\n";
  } else {
    std::cout << "hold-out: skipped (" << run.hold_out_skipped << ")\n";
  }
}

void run_intrinsics(const IntrinsicsArgs& a) {
  calib::IntrinsicsRun run;
  run.options = calibration_options(a);
  cv::Size image_size;
  cv::Mat background;
  if (a.points_opt->count() > 0) {
    if (a.board_opt->count() > 0 || a.square_opt->count() > 0 || a.marker_opt->count() > 0) {
      throw Error("--points takes no --board, --square-mm or --marker-mm (the file gives the object points)");
    }
    calib::PointsFile p = calib::load_points_file(a.points);
    image_size = p.image_size;
    run.views = std::move(p.views);
    run.source = "points file " + a.points;
  } else if (a.images_opt->count() > 0) {
    background = detect_views(a, run, image_size);
  } else {
    throw Error("give either --images GLOB (with --board and --square-mm) or --points FILE.json");
  }
  if (run.views.size() < 3) {
    LOUPE_LOG(kWarn, "only " << run.views.size() << " usable views: Zhang's method wants at least 3 views of a "
                             "planar target in different orientations");
  }
  run.calibration = calib::calibrate_intrinsics(run.views, image_size, run.options);
  if (run.views.size() >= 4) {
    calib::HoldOutOptions hold_out;
    hold_out.grid_step_px = a.hold_out_grid_px;
    try {
      run.hold_out = calib::hold_out_check(run.views, image_size, run.options, hold_out);
    } catch (const Error& e) {
      run.hold_out_skipped = e.what();
      LOUPE_LOG(kWarn, e.what());
    }
  } else {
    run.hold_out_skipped = "needs at least 4 views (2 per half), have " + std::to_string(run.views.size());
  }
  calib::write_intrinsics_yaml(a.out, run);
  print_summary(run);
  std::cout << "wrote " << a.out << '\n';
  if (!a.report.empty()) {
    const calib::IntrinsicsReportFiles files = calib::write_intrinsics_report(a.report, run, background);
    std::cout << "report: " << files.html.string() << '\n';
  }
}

}  // namespace

void add_calib_intrinsics_command(CLI::App& app) {
  CLI::App& group = command_group(app, "calib", "Calibration");
  CLI::App* cmd = group.add_subcommand(
      "intrinsics", "Camera intrinsics (Zhang, through OpenCV) from board images or given correspondences");
  auto a = std::make_shared<IntrinsicsArgs>();
  a->images_opt = cmd->add_option("--images", a->images, "Board images: file names or glob patterns (quote them)");
  a->points_opt = cmd->add_option("--points", a->points,
                                  "Correspondences JSON: {\"image_size\": [w, h], \"views\": [{\"object_points\": "
                                  "[[x,y,z],...] (mm), \"image_points\": [[u,v],...]}, ...]}");
  a->images_opt->excludes(a->points_opt);
  a->board_opt = cmd->add_option("--board", a->board,
                                 "Chessboard inner corners WIDTHxHEIGHT (e.g. 9x6); ChArUco: squares WIDTHxHEIGHT");
  a->square_opt = cmd->add_option("--square-mm", a->square_mm, "Side of a board square in mm");
  cmd->add_option("--detector", a->detector,
                  "classic (findChessboardCorners + cornerSubPix), sb (findChessboardCornersSB) or charuco")
      ->capture_default_str()
      ->check(CLI::IsMember({"classic", "sb", "charuco"}));
  a->marker_opt = cmd->add_option("--marker-mm", a->marker_mm, "ChArUco: side of a marker in mm");
  cmd->add_option("--dictionary", a->dictionary, "ChArUco: ArUco dictionary")->capture_default_str();
  cmd->add_option("--subpix-window", a->subpix_window, "classic: cornerSubPix half window in px (OpenCV sample: 11)")
      ->capture_default_str();
  cmd->add_flag("--fix-aspect", a->fix_aspect, "CALIB_FIX_ASPECT_RATIO: hold fx / fy at --aspect-ratio");
  a->aspect_opt = cmd->add_option("--aspect-ratio", a->aspect_ratio, "fx / fy with --fix-aspect")->capture_default_str();
  cmd->add_flag("--zero-tangent", a->zero_tangent, "CALIB_ZERO_TANGENT_DIST: p1 = p2 = 0");
  cmd->add_option("--radial-terms", a->radial_terms, "2 (k1, k2), 3 (k1-k3) or 6 (rational model, k1-k6)")
      ->capture_default_str()
      ->check(CLI::IsMember({2, 3, 6}));
  cmd->add_flag("--fix-principal-point", a->fix_principal_point,
                "CALIB_FIX_PRINCIPAL_POINT: (cx, cy) at the image centre");
  cmd->add_option("--hold-out-grid-px", a->hold_out_grid_px, "Spacing of the hold-out check's sample pixels")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "Output calibration YAML (OpenCV calibration sample keys)")->required();
  cmd->add_option("--report", a->report, "Report folder (per-view errors, residual plot, coverage, report.html)");
  cmd->callback([a] { run_intrinsics(*a); });
}

}  // namespace loupe::app
