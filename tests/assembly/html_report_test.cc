// Self-contained HTML reports: escaping, tables with column groups, inline SVG, images as base64
// PNG data URIs that decode back to the same pixels, nothing referring outside the page; and a
// sample run report (as paper 000 Table II, Fig. 13 and Fig. 14) rebuilt from a recorded session
// and rendered to a temporary folder.
#include "assembly/html_report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "assembly/procedure.h"
#include "assembly/report_data.h"
#include "assembly/session.h"
#include "assembly/session_replay.h"
#include "assembly/svg_plot.h"
#include "assembly/test_folders.h"
#include "core/error.h"

namespace loupe::assembly {
namespace {
namespace fs = std::filesystem;

using testing::fresh_dir;
using testing::test_root;
using testing::read_all;


std::vector<unsigned char> base64_decode(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<unsigned char> out;
  unsigned buffer = 0;
  int bits = 0;
  for (char c : text) {
    const int v = value(c);
    if (v < 0) break;  // '=' padding
    buffer = (buffer << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((buffer >> bits) & 0xFF));
    }
  }
  return out;
}

// Every data URI image of the page, decoded.
std::vector<cv::Mat> embedded_images(const std::string& html) {
  std::vector<cv::Mat> out;
  const std::string marker = "src=\"data:image/png;base64,";
  for (std::size_t at = html.find(marker); at != std::string::npos; at = html.find(marker, at + 1)) {
    const std::size_t begin = at + marker.size();
    const std::size_t end = html.find('"', begin);
    out.push_back(cv::imdecode(base64_decode(html.substr(begin, end - begin)), cv::IMREAD_UNCHANGED));
  }
  return out;
}

// Nothing outside the page: the only "http" is the SVG namespace name, which is not fetched.
void expect_self_contained(const std::string& html) {
  std::string rest = html;
  const std::string ns = "xmlns=\"http://www.w3.org/2000/svg\"";
  for (std::size_t p = rest.find(ns); p != std::string::npos; p = rest.find(ns)) rest.erase(p, ns.size());
  // The images' base64 text may hold anything ("//" too): drop it.
  const std::string data = "data:image/png;base64,";
  for (std::size_t p = rest.find(data); p != std::string::npos; p = rest.find(data, p + 1)) {
    rest.erase(p + data.size(), rest.find('"', p) - p - data.size());
  }
  for (const char* banned : {"http", "//", "<script", "<link", "@import", "href", "<iframe", "<object"}) {
    EXPECT_EQ(rest.find(banned), std::string::npos) << "found " << banned;
  }
  std::size_t sources = 0, data_sources = 0;
  for (std::size_t p = rest.find("src=\""); p != std::string::npos; p = rest.find("src=\"", p + 1)) {
    ++sources;
    if (rest.compare(p, 16, "src=\"data:image/") == 0) ++data_sources;
  }
  EXPECT_EQ(sources, data_sources);
}

TEST(HtmlReport, Base64MatchesKnownVectors) {
  auto enc = [](const std::string& s) { return base64_encode(std::vector<unsigned char>(s.begin(), s.end())); };
  // RFC 4648, section 10.
  EXPECT_EQ(enc(""), "");
  EXPECT_EQ(enc("f"), "Zg==");
  EXPECT_EQ(enc("fo"), "Zm8=");
  EXPECT_EQ(enc("foo"), "Zm9v");
  EXPECT_EQ(enc("foob"), "Zm9vYg==");
  EXPECT_EQ(enc("fooba"), "Zm9vYmE=");
  EXPECT_EQ(enc("foobar"), "Zm9vYmFy");
  const std::vector<unsigned char> high = {0xFF, 0xFE, 0x00};
  EXPECT_EQ(base64_encode(high), "//4A");
}

TEST(HtmlReport, APageWithEveryElementIsSelfContainedAndEscaped) {
  HtmlReport page("Run <1> & \"two\"");
  page.heading("Section <a>");
  page.paragraph("5 < 6 & 7 > 3");
  page.preformatted("x <y>");
  HtmlTable t;
  t.caption = "Table II";
  t.groups = {{"", 1}, {"Step", 3}, {"Errors", 2}};
  t.header = {"no", "coarse", "fine", "position", "orientation (deg)", "position (um)"};
  t.rows = {{"1", "7", "4", "8", "0.04, -0.07, 0.01", "1.2, -0.6, 1.7"},
            {"2", "8", "2", "8", "-0.01, 0.04, 0.07", "0.3, 1.6, -0.9"}};
  t.row_class = {"ok", "bad"};
  page.table(t);
  PlotOptions o;
  o.title = "errors";
  PlotSeries a;
  a.name = "a";
  a.x = {1, 2};
  a.y = {3, 4};
  page.svg(render_svg_plot({a}, o), "a <plot>");
  cv::Mat grey(30, 40, CV_8UC1);
  cv::randu(grey, 0, 255);
  cv::Mat colour(20, 50, CV_8UC3, cv::Scalar(255, 0, 0));
  page.image(grey, "grey");
  page.figure_row({{colour, "before"}, {colour, "after"}});
  const std::string html = page.html();
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<title>Run &lt;1&gt; &amp; &quot;two&quot;</title>"), std::string::npos);
  EXPECT_NE(html.find("<h2>Section &lt;a&gt;</h2>"), std::string::npos);
  EXPECT_NE(html.find("<p>5 &lt; 6 &amp; 7 &gt; 3</p>"), std::string::npos);
  EXPECT_NE(html.find("<th colspan=\"3\">Step</th>"), std::string::npos);
  EXPECT_NE(html.find("<tr class=\"bad\"><td>2</td>"), std::string::npos);
  EXPECT_NE(html.find("<figcaption>a &lt;plot&gt;</figcaption>"), std::string::npos);
  EXPECT_NE(html.find("<svg "), std::string::npos);
  expect_self_contained(html);
  const auto images = embedded_images(html);
  ASSERT_EQ(images.size(), 3u);
  EXPECT_EQ(cv::norm(images[0], grey, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(images[1], colour, cv::NORM_INF), 0.0);
}

TEST(HtmlReport, WideImagesAreScaledDownBeforeEmbedding) {
  HtmlReportOptions options;
  options.max_image_width_px = 100;
  HtmlReport page("scaled", options);
  page.image(cv::Mat(500, 1000, CV_8UC1, cv::Scalar(128)), "wide");
  const auto images = embedded_images(page.html());
  ASSERT_EQ(images.size(), 1u);
  EXPECT_EQ(images[0].cols, 100);
  EXPECT_EQ(images[0].rows, 50);
  EXPECT_NEAR(cv::mean(images[0])[0], 128.0, 0.5);
}

TEST(HtmlReport, RefusesWhatItCannotShowOrThatRefersOutside) {
  HtmlReport page("bad");
  EXPECT_THROW(page.image(cv::Mat(), "empty"), Error);
  EXPECT_THROW(page.image(cv::Mat(4, 4, CV_32FC1, cv::Scalar(0.5)), "float"), Error);
  EXPECT_THROW(page.svg("<div>not svg</div>"), Error);
  EXPECT_THROW(page.svg("<svg><script>alert(1)</script></svg>"), Error);
  EXPECT_THROW(page.svg("<svg><image href=\"http://x/y.png\"/></svg>"), Error);
  EXPECT_THROW(page.svg("<svg><rect fill=\"url(http://x)\"/></svg>"), Error);
  EXPECT_NO_THROW(page.svg("<svg><rect fill=\"url(#grad)\"/></svg>"));
  HtmlTable t;
  t.header = {"a", "b"};
  t.rows = {{"1"}};
  EXPECT_THROW(page.table(t), Error);
  t.rows = {{"1", "2"}};
  t.groups = {{"g", 3}};
  EXPECT_THROW(page.table(t), Error);
  t.groups = {};
  t.row_class = {"green"};
  EXPECT_THROW(page.table(t), Error);
  EXPECT_THROW(page.heading("x", 1), Error);
}

// A made-up alignment that logs as a procedure would: errors shrink geometrically in three
// stages (estimates with their truth), and it saves a frame of each camera before and after.
class SampleAlignment : public Procedure {
 public:
  explicit SampleAlignment(Session* session) : log_(session, *this) {}
  std::string name() const override { return "align000"; }

 protected:
  void do_step() override {
    const int s = steps();
    if (s == 1) snapshot("before alignment");
    if (s <= 7) {
      enter_stage("coarse orientation");
      const double k = std::pow(0.55, s);
      log_.log(record_kind::kEstimate,
               {{"errors", {{"dtheta_x_deg", 1.2 * k}, {"dtheta_y_deg", -0.8 * k}, {"dtheta_z_deg", 0.4 * k}}}},
               nlohmann::json{{"errors", {{"dtheta_x_deg", 1.2 * k + 0.004}, {"dtheta_y_deg", -0.8 * k - 0.003}}}});
    } else if (s <= 11) {
      enter_stage("fine orientation");
      log_.log(record_kind::kEstimate, {{"errors", {{"distance_P2_px", 6.0 - 2.5 * (s - 8)}}}});
    } else if (s <= 19) {
      enter_stage("position");
      const double k = std::pow(0.5, s - 11);
      log_.log(record_kind::kEstimate,
               {{"errors", {{"dx_um", 150.0 * k}, {"dy_um", -20.0 * k}, {"dz_um", 60.0 * k}}}},
               nlohmann::json{{"errors", {{"dx_um", 150.0 * k + 0.3}}}});
      if (s == 19) {
        snapshot("after position alignment");
        succeed();
      }
    }
  }
  void on_transition(const std::string& what) override { log_.transition(what); }

 private:
  void snapshot(const std::string& when) {
    for (const char* camera : {"C1", "C2", "C3"}) {
      cv::Mat image(120, 160, CV_8UC3, cv::Scalar(40, 40, 40));
      const int offset = steps() == 1 ? 25 : 0;
      cv::rectangle(image, {40 + offset, 50}, {120 + offset, 70}, {200, 200, 200}, cv::FILLED);
      cv::putText(image, std::string(camera) + " " + when.substr(0, 6), {5, 15}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  {0, 255, 0});
      log_.save_frame(camera, image, nlohmann::json{{"when", when}});
    }
  }
  ProcedureLog log_;
};

TEST(RunReport, ASampleReportRebuiltFromASessionHasTheTablePlotsAndImages) {
  const fs::path session_dir = fresh_dir("sample_session");
  {
    Session session(session_dir);
    SampleAlignment alignment(&session);
    while (!is_finished(alignment.step())) {
    }
    ASSERT_EQ(alignment.state(), ProcedureState::kSucceeded);
  }
  const SessionLog log = read_session(session_dir);
  const auto stage_steps = stage_steps_from_session(log, "align000");
  ASSERT_EQ(stage_steps.size(), 3u);
  EXPECT_EQ(stage_steps[0], std::make_pair(std::string("coarse orientation"), 7));
  EXPECT_EQ(stage_steps[1], std::make_pair(std::string("fine orientation"), 4));
  EXPECT_EQ(stage_steps[2], std::make_pair(std::string("position"), 8));

  std::vector<StagePlot> plots = stage_plots_from_session(log, "align000");
  ASSERT_EQ(plots.size(), 3u);
  EXPECT_EQ(plots[0].stage, "coarse orientation");
  EXPECT_EQ(plots[0].y_label, "error (deg)");
  ASSERT_EQ(plots[0].series.size(), 5u);  // three estimated, two with truth
  EXPECT_EQ(plots[0].series[0].name, "dtheta_x_deg");
  EXPECT_EQ(plots[0].series[1].name, "dtheta_x_deg (true)");
  EXPECT_TRUE(plots[0].series[1].dashed);
  EXPECT_EQ(plots[0].series[1].color, plots[0].series[0].color);
  EXPECT_EQ(plots[0].series[0].x, (std::vector<double>{1, 2, 3, 4, 5, 6, 7}));
  EXPECT_NEAR(plots[0].series[0].y[6], 1.2 * std::pow(0.55, 7), 1e-12);
  EXPECT_EQ(plots[1].y_label, "error (px)");
  EXPECT_EQ(plots[2].series[0].x.front(), 12.0);
  plots[0].thresholds = {{0.1, "0.1 deg", false}, {-0.1, "", false}};
  plots[2].log_y = true;

  RunReport report;
  report.title = "loupe run: sample";
  report.notes = {"A made-up run to show the report's parts."};
  ProcedureSummary summary;
  summary.procedure = "align000";
  summary.success = true;
  summary.stage_steps = stage_steps;
  summary.final_errors = {{"orientation_error_deg", 0.012}, {"position_error_um", 0.31}};
  report.procedures = {summary};
  ProcedureSummary failed;
  failed.procedure = "peg002";
  failed.reason = "lost registration";
  failed.final_errors = {{"lateral_error_um", 14.0}};
  report.procedures.push_back(failed);
  report.plots = plots;
  SessionReplay replay(log);
  std::map<std::string, CameraSnapshots> by_camera;
  for (const SessionRecord* frame : log.of_kind("frame")) {
    const std::string camera = frame->payload["camera"];
    by_camera[camera].camera = camera;
    by_camera[camera].images.push_back({replay.load_frame(*frame), (*frame->truth)["when"].get<std::string>()});
  }
  for (auto& [camera, snapshots] : by_camera) report.snapshots.push_back(snapshots);

  const fs::path out = fresh_dir("sample_report");
  write_run_report(out, report);
  const std::string html = read_all(out / "report.html");
  expect_self_contained(html);
  EXPECT_EQ(embedded_images(html).size(), 6u);  // 3 cameras, before and after
  int svgs = 0;
  for (std::size_t p = html.find("<svg "); p != std::string::npos; p = html.find("<svg ", p + 1)) ++svgs;
  EXPECT_EQ(svgs, 3);
  EXPECT_NE(html.find("<th colspan=\"4\">Steps</th>"), std::string::npos);  // 3 stages + all
  EXPECT_NE(html.find("<td>align000</td><td>7</td><td>4</td><td>8</td><td>19</td><td>0.012</td><td>0.31</td>"
                      "<td>-</td><td>succeeded</td>"),
            std::string::npos);
  EXPECT_NE(html.find("failed: lost registration"), std::string::npos);

  const nlohmann::json j = nlohmann::json::parse(read_all(out / "summary.json"));
  EXPECT_FALSE(j["success"].get<bool>());
  ASSERT_EQ(j["procedures"].size(), 2u);
  EXPECT_EQ(j["procedures"][0]["steps"], 19);
  EXPECT_EQ(j["procedures"][0]["stage_steps"]["fine orientation"], 4);
  EXPECT_DOUBLE_EQ(j["procedures"][0]["final_errors"]["position_error_um"].get<double>(), 0.31);
  EXPECT_EQ(j["procedures"][1]["reason"], "lost registration");
  // LOUPE_KEEP_TEST_OUTPUT=1 keeps it for looking at by hand.
  if (std::getenv("LOUPE_KEEP_TEST_OUTPUT")) std::cout << "sample report: " << (out / "report.html").string() << "\n";
}

TEST(RunReport, UnitsComeFromTheNameSuffix) {
  EXPECT_EQ(unit_of("dtheta_x_deg"), "deg");
  EXPECT_EQ(unit_of("position_error_um"), "um");
  EXPECT_EQ(unit_of("registration_error_px"), "px");
  EXPECT_EQ(unit_of("steps"), "");
  EXPECT_EQ(unit_of("_um"), "");
}

}  // namespace
}  // namespace loupe::assembly
