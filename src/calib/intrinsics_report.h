#pragma once
// The report folder of an intrinsics calibration, for whoever calibrates the bench to judge the
// result at a glance: the per-view errors (CSV and a bar chart), a residual plot (measured minus
// reprojected corner, every point of every view), a board-coverage image (how many views cover
// each part of the image, with the detected corners), and report.json + a self-contained
// report.html (images embedded) listing them with the calibration, the failed views and the
// hold-out check. Every file is written atomically.
#include <filesystem>
#include <opencv2/core.hpp>

#include "calib/intrinsics_calibration.h"

namespace loupe::calib {

struct IntrinsicsReportOptions {
  int plot_size_px = 560;       // side of the residual scatter plot
  int coverage_max_width = 1024;  // the coverage image is scaled down to at most this width
};

struct IntrinsicsReportFiles {
  std::filesystem::path per_view_csv, per_view_plot, residual_plot, coverage, json, html;
};

// Writes the folder (created if missing). `background`, if not empty, is drawn (dimmed) under
// the coverage map: one of the calibration images, at the calibration's image size.
IntrinsicsReportFiles write_intrinsics_report(const std::filesystem::path& dir, const IntrinsicsRun& run,
                                              const cv::Mat& background = {},
                                              const IntrinsicsReportOptions& options = {});

// The images of the report, 8-bit BGR.
cv::Mat draw_residual_plot(const IntrinsicsRun& run, const IntrinsicsReportOptions& options = {});
cv::Mat draw_per_view_errors(const IntrinsicsRun& run);
cv::Mat draw_coverage(const IntrinsicsRun& run, const cv::Mat& background = {},
                      const IntrinsicsReportOptions& options = {});

}  // namespace loupe::calib
