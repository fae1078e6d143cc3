#include "calib/intrinsics_report.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <system_error>

#include "core/error.h"
#include "core/image_io.h"
#include "core/json_reader.h"

namespace loupe::calib {
namespace {

namespace fs = std::filesystem;

const cv::Scalar kBlack(0, 0, 0), kGrey(170, 170, 170), kLight(225, 225, 225), kWhite(255, 255, 255);

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string short_name(const std::string& name) {
  const std::string f = fs::path(name).filename().string();
  return f.empty() ? name : f;
}

// A distinct colour per view (hues around the circle).
cv::Scalar view_colour(std::size_t i, std::size_t n) {
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(static_cast<double>(i) * 170.0 / std::max<std::size_t>(n, 1), 230, 210));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(c[0], c[1], c[2]);
}

// The smallest of 1, 2, 2.5, 5 x 10^k that is >= v.
double nice_ceiling(double v) {
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * p >= v * (1 - 1e-12)) return m * p;
  }
  return 10 * p;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.42, const cv::Scalar& colour = kBlack,
          int thickness = 1) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

double view_max_px(const std::vector<cv::Point2f>& residuals) {
  double m = 0;
  for (const cv::Point2f& r : residuals) m = std::max(m, std::hypot(static_cast<double>(r.x), static_cast<double>(r.y)));
  return m;
}

// Number of views whose board (convex hull of its image points) covers each pixel, at `scale`.
cv::Mat coverage_count(const IntrinsicsRun& run, double scale, cv::Size size) {
  cv::Mat count = cv::Mat::zeros(size, CV_16U);
  for (const CalibrationView& v : run.views) {
    std::vector<cv::Point> pts;
    for (const cv::Point2f& p : v.image_points) {
      pts.emplace_back(static_cast<int>(std::lround(p.x * scale)), static_cast<int>(std::lround(p.y * scale)));
    }
    std::vector<cv::Point> hull;
    cv::convexHull(pts, hull);
    cv::Mat mask = cv::Mat::zeros(size, CV_16U);
    cv::fillConvexPoly(mask, hull, cv::Scalar(1), cv::LINE_8);
    count += mask;
  }
  return count;
}

double coverage_scale(const IntrinsicsRun& run, const IntrinsicsReportOptions& o) {
  const int w = run.calibration.image_size.width;
  return w > o.coverage_max_width ? static_cast<double>(o.coverage_max_width) / w : 1.0;
}

std::string base64(const std::vector<uchar>& data) {
  static const char* const kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((data.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < data.size(); i += 3) {
    const unsigned b0 = data[i], b1 = i + 1 < data.size() ? data[i + 1] : 0u, b2 = i + 2 < data.size() ? data[i + 2] : 0u;
    const unsigned triple = (b0 << 16) | (b1 << 8) | b2;
    out += kTable[(triple >> 18) & 63];
    out += kTable[(triple >> 12) & 63];
    out += i + 1 < data.size() ? kTable[(triple >> 6) & 63] : '=';
    out += i + 2 < data.size() ? kTable[triple & 63] : '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

nlohmann::json matrix_json(const cv::Matx33d& K) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({K(r, 0), K(r, 1), K(r, 2)});
  return rows;
}

nlohmann::json calibration_json(const IntrinsicsCalibration& c) {
  return {{"camera_matrix", matrix_json(c.camera_matrix)},
          {"distortion_coefficients", c.distortion},
          {"avg_reprojection_error_px", c.rms_px}};
}

}  // namespace

cv::Mat draw_residual_plot(const IntrinsicsRun& run, const IntrinsicsReportOptions& o) {
  const IntrinsicsCalibration& c = run.calibration;
  const int S = std::max(o.plot_size_px, 200), legend = 240, margin = 56;
  cv::Mat img(S, S + legend, CV_8UC3, kWhite);
  double max_abs = 0;
  std::size_t points = 0;
  for (const auto& view : c.residuals) {
    for (const cv::Point2f& r : view) max_abs = std::max({max_abs, std::abs(static_cast<double>(r.x)), std::abs(static_cast<double>(r.y))});
    points += view.size();
  }
  const double range = nice_ceiling(std::max(max_abs * 1.05, 1e-3));
  const double half = (S - 2 * margin) / 2.0;
  const cv::Point2d centre(S / 2.0, S / 2.0);
  const double scale = half / range;
  const double step = range / 4;
  for (int k = -4; k <= 4; ++k) {
    const int x = static_cast<int>(std::lround(centre.x + k * step * scale));
    const int y = static_cast<int>(std::lround(centre.y + k * step * scale));
    const cv::Scalar colour = k == 0 ? kGrey : kLight;
    cv::line(img, {x, margin}, {x, S - margin}, colour, 1);
    cv::line(img, {margin, y}, {S - margin, y}, colour, 1);
    if (k % 2 == 0) {
      const std::string label = fixed(k * step, step < 0.05 ? 3 : 2);
      text(img, label, {x - 16, S - margin + 16}, 0.36);
      text(img, label, {4, y + 4}, 0.36);
    }
  }
  cv::rectangle(img, {margin, margin}, {S - margin, S - margin}, kGrey, 1);
  for (double radius : {c.rms_px}) {
    cv::circle(img, centre, static_cast<int>(std::lround(radius * scale)), kBlack, 1, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < c.residuals.size(); ++i) {
    const cv::Scalar colour = view_colour(i, c.residuals.size());
    for (const cv::Point2f& r : c.residuals[i]) {
      cv::circle(img, centre + cv::Point2d(r.x * scale, r.y * scale), 2, colour, cv::FILLED, cv::LINE_AA);
    }
  }
  text(img, "residuals (measured - reprojected), px", {margin, 20}, 0.5);
  text(img, std::to_string(points) + " points, RMS " + fixed(c.rms_px, 3) + " px (circle)", {margin, 40}, 0.42);
  text(img, "du (px)", {S - margin - 40, S - 12}, 0.4);
  text(img, "dv (px, down)", {margin + 4, margin - 6}, 0.4);
  const int rows = std::min<int>(static_cast<int>(run.views.size()), (S - 40) / 16);
  for (int i = 0; i < rows; ++i) {
    const int y = 30 + 16 * i;
    cv::rectangle(img, {S + 8, y - 9}, {S + 18, y + 1}, view_colour(static_cast<std::size_t>(i), run.views.size()),
                  cv::FILLED);
    const double rms = static_cast<std::size_t>(i) < c.per_view_rms_px.size() ? c.per_view_rms_px[static_cast<std::size_t>(i)] : 0;
    text(img, short_name(run.views[static_cast<std::size_t>(i)].name) + "  " + fixed(rms, 3), {S + 24, y}, 0.38);
  }
  if (rows < static_cast<int>(run.views.size())) {
    text(img, "... " + std::to_string(run.views.size() - static_cast<std::size_t>(rows)) + " more", {S + 24, 30 + 16 * rows},
         0.38);
  }
  return img;
}

cv::Mat draw_per_view_errors(const IntrinsicsRun& run) {
  const std::vector<double>& e = run.calibration.per_view_rms_px;
  const int n = static_cast<int>(e.size());
  const int left = 56, right = 20, top = 36, bottom = 40, bar = 26;
  const int width = std::max(420, left + right + n * bar), height = 320;
  cv::Mat img(height, width, CV_8UC3, kWhite);
  double max_e = run.calibration.rms_px;
  for (double v : e) max_e = std::max(max_e, v);
  const double range = nice_ceiling(std::max(max_e * 1.05, 1e-3));
  const double plot_h = height - top - bottom;
  const auto y_of = [&](double v) { return static_cast<int>(std::lround(height - bottom - v / range * plot_h)); };
  for (int k = 0; k <= 4; ++k) {
    const double v = range * k / 4;
    cv::line(img, {left, y_of(v)}, {width - right, y_of(v)}, kLight, 1);
    text(img, fixed(v, range < 0.2 ? 3 : 2), {4, y_of(v) + 4}, 0.36);
  }
  const double slot = static_cast<double>(width - left - right) / std::max(n, 1);
  for (int i = 0; i < n; ++i) {
    const int x0 = left + static_cast<int>(i * slot + slot * 0.15), x1 = left + static_cast<int>((i + 1) * slot - slot * 0.15);
    cv::rectangle(img, {x0, y_of(e[static_cast<std::size_t>(i)])}, {x1, y_of(0)},
                  view_colour(static_cast<std::size_t>(i), static_cast<std::size_t>(n)), cv::FILLED);
    if (n <= 40 || i % 5 == 0) text(img, std::to_string(i), {x0, height - bottom + 14}, 0.34);
  }
  cv::line(img, {left, y_of(run.calibration.rms_px)}, {width - right, y_of(run.calibration.rms_px)}, kBlack, 1,
           cv::LINE_AA);
  text(img, "per-view RMS error (px); line: all views " + fixed(run.calibration.rms_px, 3), {left, 22}, 0.45);
  text(img, "view", {width / 2 - 12, height - 8}, 0.4);
  return img;
}

cv::Mat draw_coverage(const IntrinsicsRun& run, const cv::Mat& background, const IntrinsicsReportOptions& o) {
  const cv::Size full = run.calibration.image_size;
  const double scale = coverage_scale(run, o);
  const cv::Size size(static_cast<int>(std::lround(full.width * scale)), static_cast<int>(std::lround(full.height * scale)));
  cv::Mat img;
  if (!background.empty() && background.size() == full) {
    cv::Mat bgr;
    if (background.channels() == 1) {
      cv::cvtColor(background, bgr, cv::COLOR_GRAY2BGR);
    } else if (background.channels() == 4) {
      cv::cvtColor(background, bgr, cv::COLOR_BGRA2BGR);
    } else {
      bgr = background;
    }
    cv::resize(bgr, img, size, 0, 0, cv::INTER_AREA);
    img.convertTo(img, CV_8UC3, 0.5, 40);
  } else {
    img = cv::Mat(size, CV_8UC3, cv::Scalar(60, 60, 60));
  }
  const int n = static_cast<int>(run.views.size());
  const cv::Mat count = coverage_count(run, scale, size);
  cv::Mat level;
  count.convertTo(level, CV_8U, 255.0 / std::max(n, 1));
  cv::Mat heat;
  cv::applyColorMap(level, heat, cv::COLORMAP_JET);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      if (count.at<uint16_t>(y, x) == 0) continue;
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      const cv::Vec3b h = heat.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k) p[k] = static_cast<uchar>(0.45 * p[k] + 0.55 * h[k]);
    }
  }
  for (std::size_t i = 0; i < run.views.size(); ++i) {
    for (const cv::Point2f& p : run.views[i].image_points) {
      cv::circle(img, cv::Point2d(p.x * scale, p.y * scale), 2, kWhite, cv::FILLED, cv::LINE_AA);
    }
  }
  const double covered = cv::countNonZero(count) / static_cast<double>(size.area());
  cv::rectangle(img, {0, 0}, {size.width - 1, size.height - 1}, kWhite, 1);
  text(img, "board coverage: " + std::to_string(n) + " views, " + fixed(100 * covered, 1) + " % of the image",
       {8, 18}, 0.5, kWhite, 1);
  text(img, "colour: views covering a pixel (blue 1 ... red " + std::to_string(n) + "); dots: corners", {8, 36},
       0.42, kWhite, 1);
  return img;
}

IntrinsicsReportFiles write_intrinsics_report(const fs::path& dir, const IntrinsicsRun& run,
                                              const cv::Mat& background, const IntrinsicsReportOptions& o) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create report folder: " + ec.message());
  IntrinsicsReportFiles files{dir / "per_view_errors.csv", dir / "per_view_errors.png", dir / "residuals.png",
                              dir / "coverage.png",        dir / "report.json",         dir / "report.html"};
  const IntrinsicsCalibration& c = run.calibration;

  std::ostringstream csv;
  csv << "index,name,points,rms_px,max_px,status\n";
  for (std::size_t i = 0; i < run.views.size(); ++i) {
    const double rms = i < c.per_view_rms_px.size() ? c.per_view_rms_px[i] : 0;
    const double max = i < c.residuals.size() ? view_max_px(c.residuals[i]) : 0;
    std::string name = run.views[i].name;
    std::replace(name.begin(), name.end(), ',', ';');
    csv << i << ',' << name << ',' << run.views[i].image_points.size() << ',' << fixed(rms, 5) << ',' << fixed(max, 5)
        << ",used\n";
  }
  for (const FailedView& f : run.failed_views) {
    std::string name = f.name, reason = f.reason;
    std::replace(name.begin(), name.end(), ',', ';');
    std::replace(reason.begin(), reason.end(), ',', ';');
    csv << ',' << name << ",0,,,failed: " << reason << '\n';
  }
  write_file_atomically(files.per_view_csv, csv.str());

  const cv::Mat residuals = draw_residual_plot(run, o), per_view = draw_per_view_errors(run),
                coverage = draw_coverage(run, background, o);
  write_image_atomically(files.residual_plot, residuals);
  write_image_atomically(files.per_view_plot, per_view);
  write_image_atomically(files.coverage, coverage);

  const double scale = coverage_scale(run, o);
  const cv::Size small(static_cast<int>(std::lround(c.image_size.width * scale)),
                       static_cast<int>(std::lround(c.image_size.height * scale)));
  const double covered = cv::countNonZero(coverage_count(run, scale, small)) / static_cast<double>(small.area());

  nlohmann::json j;
  j["source"] = run.source;
  j["detection"] = run.detection;
  j["image_size"] = {c.image_size.width, c.image_size.height};
  j["flags"] = c.flags;
  j["flags_text"] = run.options.describe_flags();
  j["camera_matrix"] = matrix_json(c.camera_matrix);
  j["distortion_coefficients"] = c.distortion;
  j["std_deviations"] = {{"fx", c.std_deviations.fx},
                         {"fy", c.std_deviations.fy},
                         {"cx", c.std_deviations.cx},
                         {"cy", c.std_deviations.cy},
                         {"distortion_coefficients", c.std_deviations.distortion}};
  j["avg_reprojection_error_px"] = c.rms_px;
  j["coverage_fraction"] = covered;
  nlohmann::json views = nlohmann::json::array();
  for (std::size_t i = 0; i < run.views.size(); ++i) {
    views.push_back({{"name", run.views[i].name},
                     {"points", run.views[i].image_points.size()},
                     {"rms_px", i < c.per_view_rms_px.size() ? c.per_view_rms_px[i] : 0.0},
                     {"max_px", i < c.residuals.size() ? view_max_px(c.residuals[i]) : 0.0}});
  }
  j["views"] = views;
  nlohmann::json failed = nlohmann::json::array();
  for (const FailedView& f : run.failed_views) failed.push_back({{"name", f.name}, {"reason", f.reason}});
  j["failed_views"] = failed;
  if (run.hold_out) {
    const HoldOutCheck& h = *run.hold_out;
    j["hold_out"] = {{"views_a", h.views_a}, {"views_b", h.views_b}, {"max_px", h.max_px},
                     {"rms_px", h.rms_px},   {"samples", h.samples}, {"not_inverted", h.not_inverted},
                     {"covered_max_px", h.covered_max_px}, {"covered_rms_px", h.covered_rms_px},
                     {"covered_samples", h.covered_samples}, {"rotation_deg", h.rotation_deg},
                     {"a", calibration_json(h.a)}, {"b", calibration_json(h.b)}};
  } else {
    j["hold_out_skipped"] = run.hold_out_skipped;
  }
  j["files"] = {{"per_view_errors_csv", files.per_view_csv.filename().string()},
                {"per_view_errors_plot", files.per_view_plot.filename().string()},
                {"residual_plot", files.residual_plot.filename().string()},
                {"coverage", files.coverage.filename().string()},
                {"html", files.html.filename().string()}};
  write_file_atomically(files.json, j.dump(2) + "\n");

  const auto embed = [](const cv::Mat& image) {
    std::vector<uchar> png;
    cv::imencode(".png", image, png);
    return "<img src=\"data:image/png;base64," + base64(png) + "\">";
  };
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>loupe intrinsics calibration</title>\n"
       "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
       "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}td.l{text-align:left}</style></head><body>\n";
  h << "<h1>Intrinsics calibration</h1>\n<p>" << html_escape(run.source) << "<br>" << html_escape(run.detection)
    << "<br>flags " << c.flags << " (" << html_escape(run.options.describe_flags()) << "), image "
    << c.image_size.width << " x " << c.image_size.height << "</p>\n";
  h << "<table><tr><th></th><th>value</th><th>std dev</th></tr>\n";
  const auto row = [&](const std::string& name, double v, double sd) {
    h << "<tr><td class=\"l\">" << name << "</td><td>" << fixed(v, 6) << "</td><td>" << fixed(sd, 6) << "</td></tr>\n";
  };
  row("fx (px)", c.camera_matrix(0, 0), c.std_deviations.fx);
  row("fy (px)", c.camera_matrix(1, 1), c.std_deviations.fy);
  row("cx (px)", c.camera_matrix(0, 2), c.std_deviations.cx);
  row("cy (px)", c.camera_matrix(1, 2), c.std_deviations.cy);
  static const char* const kNames[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  for (std::size_t i = 0; i < c.distortion.size() && i < 8; ++i) {
    row(kNames[i], c.distortion[i], i < c.std_deviations.distortion.size() ? c.std_deviations.distortion[i] : 0.0);
  }
  h << "</table>\n<p>RMS reprojection error " << fixed(c.rms_px, 4) << " px over " << run.views.size()
    << " views; the boards cover " << fixed(100 * covered, 1) << " % of the image.</p>\n";
  if (run.hold_out) {
    h << "<p>Hold-out check (even views vs odd views): the two models' projections differ by at most "
      << fixed(run.hold_out->max_px, 3) << " px, RMS " << fixed(run.hold_out->rms_px, 3) << " px ("
      << run.hold_out->samples << " samples over the whole image); over the part the boards covered: at most "
      << fixed(run.hold_out->covered_max_px, 3) << " px, RMS " << fixed(run.hold_out->covered_rms_px, 3) << " px.</p>\n";
  } else {
    h << "<p>Hold-out check skipped: " << html_escape(run.hold_out_skipped) << "</p>\n";
  }
  h << "<h2>Views</h2>\n<table><tr><th>#</th><th>view</th><th>points</th><th>RMS (px)</th><th>max (px)</th></tr>\n";
  for (std::size_t i = 0; i < run.views.size(); ++i) {
    h << "<tr><td>" << i << "</td><td class=\"l\">" << html_escape(run.views[i].name) << "</td><td>"
      << run.views[i].image_points.size() << "</td><td>"
      << fixed(i < c.per_view_rms_px.size() ? c.per_view_rms_px[i] : 0.0, 4) << "</td><td>"
      << fixed(i < c.residuals.size() ? view_max_px(c.residuals[i]) : 0.0, 4) << "</td></tr>\n";
  }
  h << "</table>\n<h2>Failed views</h2>\n";
  if (run.failed_views.empty()) {
    h << "<p>none</p>\n";
  } else {
    h << "<table><tr><th>view</th><th>reason</th></tr>\n";
    for (const FailedView& f : run.failed_views) {
      h << "<tr><td class=\"l\">" << html_escape(f.name) << "</td><td class=\"l\">" << html_escape(f.reason)
        << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  h << "<h2>Residuals</h2>\n" << embed(residuals) << "\n<h2>Per-view errors</h2>\n" << embed(per_view)
    << "\n<h2>Board coverage</h2>\n" << embed(coverage) << "\n</body></html>\n";
  write_file_atomically(files.html, h.str());
  return files;
}

}  // namespace loupe::calib
