#pragma once
// A self-contained HTML page (issue 6 §3: "no network"): headings, paragraphs, tables, inline
// SVG plots and images embedded as base64 PNG data URIs. It refers to nothing outside itself: no
// scripts, style sheets, fonts or links, so it opens the same from a USB stick years later. Text
// is HTML-escaped; SVG is taken from svg_plot.h and checked to be an <svg> element.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace loupe::assembly {

// A table; header groups (optional) span several header columns, as the "Step" and "Errors"
// groups of paper 000's Table II.
struct HtmlTable {
  struct Group {
    std::string label;
    int span = 1;
  };
  std::string caption;
  std::vector<Group> groups;  // spans must add up to header.size() when given
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // each as long as header
  // Optional per-row class: "ok" (green) or "bad" (red), or empty.
  std::vector<std::string> row_class;
};

// An image with its caption, for a row of figures (a camera before and after).
struct HtmlFigure {
  cv::Mat image;  // CV_8UC1, CV_8UC3 (BGR) or CV_8UC4 (BGRA)
  std::string caption;
};

struct HtmlReportOptions {
  // Images wider than this are scaled down (INTER_AREA) before they are embedded, to keep the page
  // small; 0 keeps them as they are.
  int max_image_width_px = 800;
};

class HtmlReport {
 public:
  explicit HtmlReport(std::string title, const HtmlReportOptions& options = {});

  void heading(const std::string& text, int level = 2);  // level 2..4 (the title is level 1)
  void paragraph(const std::string& text);
  void preformatted(const std::string& text);
  // Throws loupe::Error when a row or the groups do not match the header.
  void table(const HtmlTable& table);
  // An SVG element (from render_svg_plot); throws when it is not one or refers outside itself.
  void svg(const std::string& svg_markup, const std::string& caption = "");
  void image(const cv::Mat& image, const std::string& caption = "");
  // Figures side by side (wrapping on narrow windows).
  void figure_row(const std::vector<HtmlFigure>& figures);

  std::string html() const;
  // Writes the page atomically; creates the parent folder.
  void write(const std::filesystem::path& file) const;

 private:
  std::string figure(const cv::Mat& image, const std::string& caption) const;

  std::string title_;
  HtmlReportOptions options_;
  std::string body_;
};

std::string html_escape(const std::string& text);
std::string base64_encode(const std::vector<unsigned char>& bytes);
// "data:image/png;base64,...". Throws loupe::Error for an empty image or one PNG cannot hold.
std::string png_data_uri(const cv::Mat& image);

}  // namespace loupe::assembly
