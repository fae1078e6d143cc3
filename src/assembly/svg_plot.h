#pragma once
// Line plots as self-contained SVG text, for the reports (issue 6 §3): several series against the
// control step (as paper 000 Fig. 13: errors of each stage against the step), or an error's
// empirical CDF over Monte-Carlo trials. Axes with "nice" ticks, labels with units, a legend, an
// optional log scale, threshold lines. No scripts, fonts or links: the text is valid on its own
// (standalone .svg file) and inline in HTML. Text is XML-escaped.
#include <optional>
#include <string>
#include <vector>

namespace loupe::assembly {

enum class SeriesStyle {
  kLineAndMarkers,  // straight segments through the points, a dot at each
  kLine,
  kMarkers,
  kSteps,  // a staircase (holds each value until the next x): for CDFs
};

struct PlotSeries {
  std::string name;  // shown in the legend
  std::vector<double> x;
  std::vector<double> y;  // same length as x; a NaN breaks the line there
  SeriesStyle style = SeriesStyle::kLineAndMarkers;
  std::string color;  // CSS colour ("#1f77b4"); empty: the next colour of the palette
  bool dashed = false;
};

// A horizontal (value of y) or vertical (value of x) line across the plot, e.g. a stopping
// threshold of a controller or a target of the trials.
struct ThresholdLine {
  double value = 0.0;
  std::string label;
  bool vertical = false;
  std::string color = "#d62728";
  // A horizontal line's label goes above its right end, or its left end when this is set (a
  // vertical line's goes at its foot, on the side with more room).
  bool label_left = false;
};

struct PlotOptions {
  int width_px = 640;
  int height_px = 360;
  std::string title;
  std::string x_label = "step";  // with units where it has some: "position error (um)"
  std::string y_label;
  bool log_y = false;  // points with y <= 0 are left out (and counted in a note under the plot)
  bool integer_x = false;  // ticks only at integers (control steps)
  std::optional<double> x_min, x_max, y_min, y_max;  // default: from the data (and thresholds)
  std::vector<ThresholdLine> thresholds;
  bool legend = true;
};

// Renders the series. Throws loupe::Error for sizes below 160 x 120, a series whose x and y
// differ in length, a non-finite x, or limits with min >= max (or <= 0 on a log axis). Series
// with no finite point are listed in the legend but draw nothing; with no data at all the axes
// span [0, 1].
std::string render_svg_plot(const std::vector<PlotSeries>& series, const PlotOptions& options);

// Escapes &, <, >, " and ' for XML text and attribute values.
std::string xml_escape(const std::string& text);

// The empirical CDF of `values` (non-finite values dropped) as a staircase series: x the sorted
// values, y the fraction of values <= x, starting at (min, 0).
PlotSeries cdf_series(const std::string& name, std::vector<double> values);

// "Nice" tick positions covering [lo, hi] (about `target` of them, at 1, 2 or 5 times a power of
// ten; only integers when integer_only), for tests and for other plots.
std::vector<double> nice_ticks(double lo, double hi, int target, bool integer_only = false);
// Ticks of a log axis: every decade, with 2 and 5 between when the range is short.
std::vector<double> log_ticks(double lo, double hi);

}  // namespace loupe::assembly
