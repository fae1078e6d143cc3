// SVG line plots: well-formed XML (checked by a small parser here), escaped text, nice ticks,
// log scale, thresholds, CDFs, and errors for bad input.
#include "assembly/svg_plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <regex>

#include "core/error.h"

namespace loupe::assembly {
namespace {

// A strict-enough XML well-formedness check: balanced tags, quoted attributes, known entities, no
// stray '<' or '&'. Returns "" when well formed, else what is wrong and where.
std::string xml_problem(const std::string& s) {
  std::vector<std::string> stack;
  std::size_t i = 0;
  auto name_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == ':'; };
  while (i < s.size()) {
    if (s[i] == '&') {
      const std::size_t semi = s.find(';', i);
      if (semi == std::string::npos) return "unterminated entity at " + std::to_string(i);
      const std::string e = s.substr(i, semi - i + 1);
      if (e != "&amp;" && e != "&lt;" && e != "&gt;" && e != "&quot;" && e != "&#39;") return "entity " + e;
      i = semi + 1;
      continue;
    }
    if (s[i] != '<') {
      if (s[i] == '>') return "stray > at " + std::to_string(i);
      ++i;
      continue;
    }
    const bool closing = i + 1 < s.size() && s[i + 1] == '/';
    std::size_t j = i + (closing ? 2 : 1);
    const std::size_t name_start = j;
    while (j < s.size() && name_char(s[j])) ++j;
    const std::string name = s.substr(name_start, j - name_start);
    if (name.empty()) return "tag without a name at " + std::to_string(i);
    if (closing) {
      if (j >= s.size() || s[j] != '>') return "bad closing tag " + name;
      if (stack.empty() || stack.back() != name) return "</" + name + "> does not close <" + (stack.empty() ? "" : stack.back()) + ">";
      stack.pop_back();
      i = j + 1;
      continue;
    }
    // Attributes: name="value" with no '<' or unescaped '&' inside.
    while (true) {
      while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
      if (j >= s.size()) return "unterminated tag " + name;
      if (s[j] == '>') {
        stack.push_back(name);
        i = j + 1;
        break;
      }
      if (s[j] == '/' && j + 1 < s.size() && s[j + 1] == '>') {
        i = j + 2;
        break;
      }
      const std::size_t a = j;
      while (j < s.size() && name_char(s[j])) ++j;
      if (j == a || j >= s.size() || s[j] != '=' || j + 1 >= s.size() || s[j + 1] != '"') {
        return "bad attribute in <" + name + "> at " + std::to_string(a);
      }
      const std::size_t end = s.find('"', j + 2);
      if (end == std::string::npos) return "unterminated attribute in <" + name + ">";
      const std::string value = s.substr(j + 2, end - j - 2);
      if (value.find('<') != std::string::npos) return "< in an attribute of <" + name + ">";
      const std::string problem = xml_problem(value);
      if (!problem.empty()) return "attribute of <" + name + ">: " + problem;
      j = end + 1;
    }
  }
  if (!stack.empty()) return "<" + stack.back() + "> not closed";
  return "";
}

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

PlotSeries series(const std::string& name, std::vector<double> y) {
  PlotSeries s;
  s.name = name;
  for (std::size_t i = 0; i < y.size(); ++i) s.x.push_back(static_cast<double>(i + 1));
  s.y = std::move(y);
  return s;
}

TEST(SvgPlot, TheCheckerHere) {
  EXPECT_EQ(xml_problem("<a x=\"1\"><b/>t &amp; u</a>"), "");
  EXPECT_NE(xml_problem("<a><b></a>"), "");
  EXPECT_NE(xml_problem("<a>x & y</a>"), "");
  EXPECT_NE(xml_problem("<a x=1></a>"), "");
}

TEST(SvgPlot, ALikeFig13PlotIsWellFormedWithAxesLegendAndThresholds) {
  // Coarse-orientation errors about X, Y, Z against the step, as paper 000 Fig. 13(a).
  const std::vector<PlotSeries> s = {series("dtheta_x", {1.2, 0.6, 0.31, 0.15, 0.09, 0.05, 0.04}),
                                     series("dtheta_y", {-0.8, -0.5, -0.3, -0.2, -0.12, -0.09, -0.07}),
                                     series("dtheta_z", {0.4, 0.2, 0.1, 0.05, 0.02, 0.01, 0.01})};
  PlotOptions o;
  o.title = "coarse orientation <X, Y & Z>";
  o.y_label = "orientation error (deg)";
  o.x_label = "control step";
  o.integer_x = true;
  o.thresholds = {{0.1, "+0.1 deg", false, "#d62728"}, {-0.1, "-0.1 deg", false, "#d62728"}};
  const std::string svg = render_svg_plot(s, o);
  EXPECT_EQ(xml_problem(svg), "") << svg;
  EXPECT_EQ(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0), 0u);
  EXPECT_NE(svg.find("coarse orientation &lt;X, Y &amp; Z&gt;"), std::string::npos);
  EXPECT_NE(svg.find(">orientation error (deg)</text>"), std::string::npos);
  EXPECT_NE(svg.find(">control step</text>"), std::string::npos);
  EXPECT_EQ(count(svg, "<polyline"), 3);
  EXPECT_EQ(count(svg, "<circle"), 21);
  EXPECT_EQ(count(svg, "stroke-dasharray=\"6 4\""), 2);  // the thresholds
  for (const char* name : {">dtheta_x</text>", ">dtheta_y</text>", ">dtheta_z</text>", ">+0.1 deg</text>"}) {
    EXPECT_NE(svg.find(name), std::string::npos) << name;
  }
  // Integer step ticks 1..7 on x.
  for (int k = 1; k <= 7; ++k) {
    EXPECT_NE(svg.find("text-anchor=\"middle\">" + std::to_string(k) + "</text>"), std::string::npos) << k;
  }
  EXPECT_EQ(svg.find("text-anchor=\"middle\">1.5</text>"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
}

TEST(SvgPlot, NiceTicksAreRoundAndCoverTheRange) {
  EXPECT_EQ(nice_ticks(0.0, 1.0, 5), (std::vector<double>{0.0, 0.2, 0.4, 0.6, 0.8, 1.0}));
  EXPECT_EQ(nice_ticks(-0.8, 1.2, 4), (std::vector<double>{-0.5, 0.0, 0.5, 1.0}));
  EXPECT_EQ(nice_ticks(1.0, 3.0, 10, true), (std::vector<double>{1.0, 2.0, 3.0}));
  const auto t = nice_ticks(0.0013, 0.0191, 5);
  ASSERT_FALSE(t.empty());
  EXPECT_NEAR(t[1] - t[0], 0.005, 1e-15);
  EXPECT_TRUE(nice_ticks(1.0, 1.0, 5).empty());
  EXPECT_EQ(log_ticks(1e-3, 1e1), (std::vector<double>{1e-3, 1e-2, 1e-1, 1.0, 1e1}));
  const auto fine = log_ticks(0.1, 10.0);
  ASSERT_EQ(fine.size(), 7u);  // 0.1 0.2 0.5 1 2 5 10
  EXPECT_DOUBLE_EQ(fine[2], 0.5);
}

TEST(SvgPlot, ALogScaleLeavesOutNonPositivePointsAndSaysSo) {
  PlotOptions o;
  o.log_y = true;
  o.y_label = "position error (um)";
  const std::string svg = render_svg_plot({series("|dx|", {150.0, 40.0, 9.0, 2.0, 0.0, 0.4, 0.3})}, o);
  EXPECT_EQ(xml_problem(svg), "") << svg;
  EXPECT_NE(svg.find("1 point with y &lt;= 0 not shown (log scale)"), std::string::npos);
  EXPECT_EQ(count(svg, "<polyline"), 2);  // broken at the zero
  EXPECT_EQ(count(svg, "<circle"), 6);
  for (const char* tick : {">0.1</text>", ">1</text>", ">10</text>", ">100</text>", ">1000</text>"}) {
    EXPECT_NE(svg.find(tick), std::string::npos) << tick;
  }
  o.y_min = 0.0;
  EXPECT_THROW(render_svg_plot({}, o), Error);
}

TEST(SvgPlot, NaNBreaksTheLineAndEmptyPlotsStillRender) {
  const std::string svg = render_svg_plot({series("a", {1.0, std::nan(""), 2.0, 3.0})}, PlotOptions{});
  EXPECT_EQ(count(svg, "<polyline"), 1);  // the first point alone makes no segment
  EXPECT_EQ(count(svg, "<circle"), 3);
  const std::string empty = render_svg_plot({}, PlotOptions{});
  EXPECT_EQ(xml_problem(empty), "");
  EXPECT_EQ(count(empty, "<polyline"), 0);
}

TEST(SvgPlot, ACdfIsAStaircaseFromZeroToOne) {
  const PlotSeries c = cdf_series("err", {3.0, 1.0, 2.0, 2.0, std::nan("")});
  EXPECT_EQ(c.style, SeriesStyle::kSteps);
  EXPECT_EQ(c.x, (std::vector<double>{1.0, 1.0, 2.0, 3.0}));
  EXPECT_EQ(c.y, (std::vector<double>{0.0, 0.25, 0.75, 1.0}));
  PlotOptions o;
  o.x_label = "orientation error (deg)";
  o.y_min = 0;
  o.y_max = 1;
  o.thresholds = {{2.5, "target", true}};
  const std::string svg = render_svg_plot({c}, o);
  EXPECT_EQ(xml_problem(svg), "");
  // A staircase of 4 points has 3 risers: 4 + 3 vertices.
  const std::regex points("points=\"([^\"]*)\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, points));
  EXPECT_EQ(count(m[1].str(), ","), 7);
}

TEST(SvgPlot, RefusesBadInput) {
  PlotSeries bad = series("bad", {1.0, 2.0});
  bad.x.pop_back();
  EXPECT_THROW(render_svg_plot({bad}, PlotOptions{}), Error);
  PlotSeries inf_x = series("inf", {1.0, 2.0});
  inf_x.x[0] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(render_svg_plot({inf_x}, PlotOptions{}), Error);
  PlotOptions tiny;
  tiny.width_px = 100;
  EXPECT_THROW(render_svg_plot({}, tiny), Error);
  PlotOptions inverted;
  inverted.x_min = 5;
  inverted.x_max = 1;
  EXPECT_THROW(render_svg_plot({}, inverted), Error);
}

TEST(SvgPlot, EscapesTextAndCutsLongLegendNames) {
  EXPECT_EQ(xml_escape("a<b>&\"c'\x01"), "a&lt;b&gt;&amp;&quot;c&#39; ");
  const std::string name(200, 'n');
  const std::string svg = render_svg_plot({series(name + "<&>", {1, 2})}, PlotOptions{});
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_EQ(svg.find(name), std::string::npos);
  EXPECT_NE(svg.find("...</text>"), std::string::npos);
}

}  // namespace
}  // namespace loupe::assembly
