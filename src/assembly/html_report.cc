#include "assembly/html_report.h"

#include "assembly/svg_plot.h"

#include <algorithm>
#include <cctype>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/build_info.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::assembly {

namespace {

// All of the page's style: no external sheet or font.
constexpr const char* kStyle = R"css(
body { font-family: sans-serif; margin: 24px auto; max-width: 1200px; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; border-bottom: 2px solid #444; padding-bottom: 4px; }
h2 { font-size: 1.3em; margin-top: 1.6em; border-bottom: 1px solid #bbb; }
h3 { font-size: 1.1em; margin-top: 1.2em; }
table { border-collapse: collapse; margin: 12px 0; font-size: 0.92em; }
caption { caption-side: top; text-align: left; font-weight: bold; padding: 4px 0; }
th, td { border: 1px solid #bbb; padding: 3px 8px; text-align: right; }
th { background: #eee; text-align: center; }
td:first-child { text-align: left; }
tr.ok td { background: #e8f5e9; }
tr.bad td { background: #fdecea; }
figure { display: inline-block; margin: 8px 12px 8px 0; vertical-align: top; }
figure img { max-width: 100%; border: 1px solid #999; }
figcaption { font-size: 0.9em; color: #444; }
.figures { display: flex; flex-wrap: wrap; align-items: flex-start; }
pre { background: #f6f6f6; padding: 8px; overflow-x: auto; }
)css";

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

// HTML text needs what XML text needs (the SVG's escaping): one implementation for both.
std::string html_escape(const std::string& text) { return xml_escape(text); }

std::string base64_encode(const std::vector<unsigned char>& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    const unsigned v = (bytes[i] << 16) | (rest == 2 ? bytes[i + 1] << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string png_data_uri(const cv::Mat& image) {
  if (image.empty()) throw Error("html report: cannot embed an empty image");
  const int depth = image.depth();
  const int channels = image.channels();
  if ((depth != CV_8U && depth != CV_16U) || (channels != 1 && channels != 3 && channels != 4)) {
    throw Error("html report: cannot embed an image of type " + cv::typeToString(image.type()) +
                " as PNG (8- or 16-bit, 1, 3 or 4 channels)");
  }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", image, png)) throw Error("html report: PNG encoding failed");
  return "data:image/png;base64," + base64_encode(png);
}

HtmlReport::HtmlReport(std::string title, const HtmlReportOptions& options)
    : title_(std::move(title)), options_(options) {
  if (options.max_image_width_px < 0) throw Error("html report: max_image_width_px must be >= 0");
}

void HtmlReport::heading(const std::string& text, int level) {
  if (level < 2 || level > 4) throw Error("html report: heading level " + std::to_string(level) + " (2..4)");
  const std::string tag = "h" + std::to_string(level);
  body_ += "<" + tag + ">" + html_escape(text) + "</" + tag + ">\n";
}

void HtmlReport::paragraph(const std::string& text) { body_ += "<p>" + html_escape(text) + "</p>\n"; }

void HtmlReport::preformatted(const std::string& text) { body_ += "<pre>" + html_escape(text) + "</pre>\n"; }

void HtmlReport::table(const HtmlTable& t) {
  const std::string where = "html report table \"" + t.caption + "\"";
  if (t.header.empty()) throw Error(where + ": no header");
  if (!t.groups.empty()) {
    int span = 0;
    for (const auto& g : t.groups) {
      if (g.span < 1) throw Error(where + ": group \"" + g.label + "\" spans " + std::to_string(g.span) + " columns");
      span += g.span;
    }
    if (span != static_cast<int>(t.header.size())) {
      throw Error(where + ": the groups span " + std::to_string(span) + " columns, the header has " +
                  std::to_string(t.header.size()));
    }
  }
  if (!t.row_class.empty() && t.row_class.size() != t.rows.size()) {
    throw Error(where + ": " + std::to_string(t.row_class.size()) + " row classes for " +
                std::to_string(t.rows.size()) + " rows");
  }
  std::string out = "<table>\n";
  if (!t.caption.empty()) out += "<caption>" + html_escape(t.caption) + "</caption>\n";
  out += "<thead>\n";
  if (!t.groups.empty()) {
    out += "<tr>";
    for (const auto& g : t.groups) {
      out += g.span > 1 ? "<th colspan=\"" + std::to_string(g.span) + "\">" : "<th>";
      out += html_escape(g.label) + "</th>";
    }
    out += "</tr>\n";
  }
  out += "<tr>";
  for (const auto& h : t.header) out += "<th>" + html_escape(h) + "</th>";
  out += "</tr>\n</thead>\n<tbody>\n";
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    if (t.rows[r].size() != t.header.size()) {
      throw Error(where + ": row " + std::to_string(r) + " has " + std::to_string(t.rows[r].size()) +
                  " cells, the header " + std::to_string(t.header.size()));
    }
    const std::string cls = t.row_class.empty() ? "" : t.row_class[r];
    if (!cls.empty() && cls != "ok" && cls != "bad") throw Error(where + ": row class \"" + cls + "\" (ok or bad)");
    out += cls.empty() ? "<tr>" : "<tr class=\"" + cls + "\">";
    for (const auto& cell : t.rows[r]) out += "<td>" + html_escape(cell) + "</td>";
    out += "</tr>\n";
  }
  out += "</tbody>\n</table>\n";
  body_ += out;
}

void HtmlReport::svg(const std::string& svg_markup, const std::string& caption) {
  const std::string s = trim(svg_markup);
  const std::string l = lower(s);
  if (l.rfind("<svg", 0) != 0 || l.size() < 10 || l.substr(l.size() - 6) != "</svg>") {
    throw Error("html report: the figure \"" + caption + "\" is not an <svg> element");
  }
  // Self-contained: no scripts, no links, no external images, fonts or styles.
  for (const char* banned : {"<script", "href", "<image", "<foreignobject", "@import", "<link"}) {
    if (l.find(banned) != std::string::npos) {
      throw Error("html report: the figure \"" + caption + "\" holds \"" + banned + "\" (must be self-contained)");
    }
  }
  for (std::size_t at = l.find("url("); at != std::string::npos; at = l.find("url(", at + 4)) {
    if (at + 4 >= l.size() || l[at + 4] != '#') {
      throw Error("html report: the figure \"" + caption + "\" refers to an external url()");
    }
  }
  body_ += "<figure>\n" + s + "\n";
  if (!caption.empty()) body_ += "<figcaption>" + html_escape(caption) + "</figcaption>\n";
  body_ += "</figure>\n";
}

std::string HtmlReport::figure(const cv::Mat& image, const std::string& caption) const {
  cv::Mat shown = image;
  if (options_.max_image_width_px > 0 && image.cols > options_.max_image_width_px) {
    const double scale = static_cast<double>(options_.max_image_width_px) / image.cols;
    cv::resize(image, shown,
               {options_.max_image_width_px, std::max(1, static_cast<int>(std::lround(image.rows * scale)))}, 0, 0,
               cv::INTER_AREA);
  }
  std::string out = "<figure><img alt=\"" + html_escape(caption) + "\" width=\"" + std::to_string(shown.cols) +
                    "\" height=\"" + std::to_string(shown.rows) + "\" src=\"" + png_data_uri(shown) + "\"/>";
  if (!caption.empty()) out += "<figcaption>" + html_escape(caption) + "</figcaption>";
  out += "</figure>\n";
  return out;
}

void HtmlReport::image(const cv::Mat& image, const std::string& caption) { body_ += figure(image, caption); }

void HtmlReport::figure_row(const std::vector<HtmlFigure>& figures) {
  std::string out = "<div class=\"figures\">\n";
  for (const auto& f : figures) out += figure(f.image, f.caption);
  out += "</div>\n";
  body_ += out;
}

std::string HtmlReport::html() const {
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n";
  out += "<meta name=\"generator\" content=\"" + html_escape(loupe_version_line()) + "\"/>\n<title>" +
         html_escape(title_) + "</title>\n";
  out += "<style>" + std::string(kStyle) + "</style>\n</head>\n<body>\n";
  out += "<h1>" + html_escape(title_) + "</h1>\n" + body_;
  out += "<footer><p>Made by " + html_escape(loupe_version_line()) + ".</p></footer>\n</body>\n</html>\n";
  return out;
}

void HtmlReport::write(const std::filesystem::path& file) const {
  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  if (ec) throw Error(file.string() + ": cannot create the report's folder: " + ec.message());
  write_file_atomically(file, html());
}

}  // namespace loupe::assembly
