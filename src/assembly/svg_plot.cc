#include "assembly/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "core/error.h"

namespace loupe::assembly {

namespace {

constexpr const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b",
                                    "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#d62728"};
constexpr double kCharWidthPx = 6.5;  // of the 11 px sans-serif legend and tick text, roughly

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// A tick label: as many decimals as the tick spacing needs, %g for extreme magnitudes.
std::string tick_label(double v, double spacing, bool log_axis) {
  char buf[32];
  if (std::abs(v) < spacing * 1e-9) v = 0.0;  // no "-0.00"
  const double mag = std::max(std::abs(v), spacing);
  if (log_axis || mag >= 1e6 || (mag > 0 && mag < 1e-4)) {
    std::snprintf(buf, sizeof buf, "%g", v);
  } else {
    const int decimals = spacing > 0 ? std::clamp(static_cast<int>(-std::floor(std::log10(spacing) + 1e-9)), 0, 8) : 0;
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

double nice_step(double span, int target, bool integer_only) {
  const double raw = span / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  double step = (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * mag;
  if (integer_only) step = std::max(1.0, std::round(step));
  return step;
}

// An axis: its data range made presentable, the ticks, and the map to pixels.
struct Axis {
  double lo = 0.0, hi = 1.0;
  bool log = false;
  std::vector<double> ticks;
  double spacing = 1.0;
  double t(double v) const { return log ? std::log10(v) : v; }
  // Fraction along the axis, 0 at lo, 1 at hi.
  double frac(double v) const { return (t(v) - t(lo)) / (t(hi) - t(lo)); }
};

Axis make_axis(Range data, std::optional<double> fixed_lo, std::optional<double> fixed_hi, bool log,
               bool integer_only, int target_ticks, const char* which) {
  Axis a;
  a.log = log;
  if (fixed_lo) data.lo = *fixed_lo;
  if (fixed_hi) data.hi = *fixed_hi;
  if (fixed_lo && fixed_hi && !(*fixed_lo < *fixed_hi)) {
    throw Error(std::string("svg plot: ") + which + " limits need min < max (got " + num(*fixed_lo) + ", " +
                num(*fixed_hi) + ")");
  }
  if (log) {
    if ((fixed_lo && *fixed_lo <= 0) || (fixed_hi && *fixed_hi <= 0)) {
      throw Error(std::string("svg plot: ") + which + " limits of a log axis must be > 0");
    }
    if (data.empty()) data.lo = 1.0, data.hi = 10.0;
    if (data.lo == data.hi) data.lo /= 10.0, data.hi *= 10.0;
    a.lo = fixed_lo ? *fixed_lo : std::pow(10.0, std::floor(std::log10(data.lo) + 1e-9));
    a.hi = fixed_hi ? *fixed_hi : std::pow(10.0, std::ceil(std::log10(data.hi) - 1e-9));
    if (!(a.lo < a.hi)) a.hi = a.lo * 10.0;
    a.ticks = log_ticks(a.lo, a.hi);
    return a;
  }
  if (data.empty()) data.lo = 0.0, data.hi = 1.0;
  if (data.lo == data.hi) {
    const double pad = integer_only ? 1.0 : (data.lo == 0.0 ? 1.0 : std::abs(data.lo) * 0.1);
    data.lo -= pad;
    data.hi += pad;
  }
  a.spacing = nice_step(data.hi - data.lo, target_ticks, integer_only);
  a.lo = fixed_lo ? *fixed_lo : std::floor(data.lo / a.spacing + 1e-9) * a.spacing;
  a.hi = fixed_hi ? *fixed_hi : std::ceil(data.hi / a.spacing - 1e-9) * a.spacing;
  if (!(a.lo < a.hi)) a.hi = a.lo + a.spacing;
  a.ticks = nice_ticks(a.lo, a.hi, target_ticks, integer_only);
  if (!a.ticks.empty() && a.ticks.size() > 1) a.spacing = a.ticks[1] - a.ticks[0];
  return a;
}

}  // namespace

std::string xml_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default:
        // Control characters other than tab and newline are not allowed in XML 1.0.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') {
          out += ' ';
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::vector<double> nice_ticks(double lo, double hi, int target, bool integer_only) {
  std::vector<double> ticks;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) return ticks;
  const double step = nice_step(hi - lo, target, integer_only);
  // step = m 10^e with m in {1, 2, 5, 10}: k m / 10^-e is the double nearest the decimal tick
  // (k * step would give 0.6000000000000001 for 3 * 0.2).
  const int e = static_cast<int>(std::floor(std::log10(step) + 1e-9));
  const double m = std::round(step / std::pow(10.0, e));
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first;; k += 1.0) {
    double v = e >= 0 ? k * m * std::pow(10.0, e) : (k * m) / std::pow(10.0, -e);
    if (v > hi + step * 1e-9) break;
    if (std::abs(v) < step * 1e-9) v = 0.0;
    ticks.push_back(v);
    if (ticks.size() > 1000) break;
  }
  return ticks;
}

std::vector<double> log_ticks(double lo, double hi) {
  std::vector<double> ticks;
  if (!(lo > 0) || !(hi > lo) || !std::isfinite(hi)) return ticks;
  const int d0 = static_cast<int>(std::floor(std::log10(lo) + 1e-9));
  const int d1 = static_cast<int>(std::ceil(std::log10(hi) - 1e-9));
  const bool fine = d1 - d0 <= 2;
  for (int d = d0; d <= d1; ++d) {
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && !fine) continue;
      const double v = m * std::pow(10.0, d);
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) ticks.push_back(v);
    }
  }
  return ticks;
}

PlotSeries cdf_series(const std::string& name, std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
               values.end());
  std::sort(values.begin(), values.end());
  PlotSeries s;
  s.name = name;
  s.style = SeriesStyle::kSteps;
  if (values.empty()) return s;
  s.x.push_back(values.front());
  s.y.push_back(0.0);
  const double n = static_cast<double>(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    // Equal values make one rise.
    if (i + 1 < values.size() && values[i + 1] == values[i]) continue;
    s.x.push_back(values[i]);
    s.y.push_back(static_cast<double>(i + 1) / n);
  }
  return s;
}

std::string render_svg_plot(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  if (o.width_px < 160 || o.height_px < 120) {
    throw Error("svg plot \"" + o.title + "\": size " + std::to_string(o.width_px) + "x" +
                std::to_string(o.height_px) + " is below 160x120");
  }
  Range xr, yr;
  int hidden_nonpositive = 0;
  for (const auto& s : series) {
    if (s.x.size() != s.y.size()) {
      throw Error("svg plot \"" + o.title + "\": series \"" + s.name + "\" has " + std::to_string(s.x.size()) +
                  " x values and " + std::to_string(s.y.size()) + " y values");
    }
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i])) {
        throw Error("svg plot \"" + o.title + "\": series \"" + s.name + "\" x[" + std::to_string(i) +
                    "] is not finite");
      }
      if (!std::isfinite(s.y[i])) continue;
      if (o.log_y && s.y[i] <= 0) {
        ++hidden_nonpositive;
        continue;
      }
      xr.add(s.x[i]);
      yr.add(s.y[i]);
    }
  }
  for (const auto& t : o.thresholds) {
    if (!std::isfinite(t.value)) continue;
    if (t.vertical) {
      xr.add(t.value);
    } else if (!o.log_y || t.value > 0) {
      yr.add(t.value);
    }
  }
  const Axis xa = make_axis(xr, o.x_min, o.x_max, false, o.integer_x, std::max(2, o.width_px / 90), "x");
  const Axis ya = make_axis(yr, o.y_min, o.y_max, o.log_y, false, std::max(2, o.height_px / 60), "y");

  // Layout: the y tick labels decide the left margin, the legend the right one.
  std::size_t widest_tick = 1;
  for (double v : ya.ticks) widest_tick = std::max(widest_tick, tick_label(v, ya.spacing, ya.log).size());
  std::size_t widest_name = 0;
  for (const auto& s : series) widest_name = std::max(widest_name, s.name.size());
  const bool legend = o.legend && !series.empty();
  const double legend_w = legend ? std::min(o.width_px * 0.4, 34.0 + kCharWidthPx * static_cast<double>(widest_name)) : 0.0;
  const double left = 24.0 + kCharWidthPx * static_cast<double>(widest_tick) + 8.0;
  const double right = legend ? legend_w + 16.0 : 16.0;
  const double top = o.title.empty() ? 14.0 : 32.0;
  const double bottom = 46.0 + (hidden_nonpositive > 0 ? 14.0 : 0.0);
  const double pw = o.width_px - left - right;
  const double ph = o.height_px - top - bottom;
  if (pw < 40 || ph < 40) {
    throw Error("svg plot \"" + o.title + "\": " + std::to_string(o.width_px) + "x" + std::to_string(o.height_px) +
                " leaves no room for the plot (long legend names?)");
  }
  auto px = [&](double x) { return left + xa.frac(x) * pw; };
  auto py = [&](double y) { return top + (1.0 - ya.frac(y)) * ph; };
  // Plots of the same size share a clip rectangle, so equal ids on one page are harmless.
  const std::string clip_id = "loupe-plot-clip-" + std::to_string(static_cast<int>(left)) + "-" +
                              std::to_string(static_cast<int>(top)) + "-" + std::to_string(static_cast<int>(pw)) +
                              "-" + std::to_string(static_cast<int>(ph));

  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width_px << "\" height=\"" << o.height_px
      << "\" viewBox=\"0 0 " << o.width_px << " " << o.height_px
      << "\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">\n";
  svg << "<title>" << xml_escape(o.title.empty() ? o.y_label + " against " + o.x_label : o.title) << "</title>\n";
  svg << "<defs><clipPath id=\"" << clip_id << "\"><rect x=\"" << num(left) << "\" y=\"" << num(top)
      << "\" width=\"" << num(pw) << "\" height=\"" << num(ph) << "\"/></clipPath></defs>\n";
  svg << "<rect x=\"0\" y=\"0\" width=\"" << o.width_px << "\" height=\"" << o.height_px << "\" fill=\"#ffffff\"/>\n";
  if (!o.title.empty()) {
    svg << "<text x=\"" << num(left + pw / 2) << "\" y=\"20\" text-anchor=\"middle\" font-size=\"13\" "
        << "font-weight=\"bold\">" << xml_escape(o.title) << "</text>\n";
  }
  // Grid and ticks.
  svg << "<g stroke=\"#e5e5e5\" stroke-width=\"1\">\n";
  for (double v : xa.ticks) svg << "<line x1=\"" << num(px(v)) << "\" y1=\"" << num(top) << "\" x2=\"" << num(px(v))
                                << "\" y2=\"" << num(top + ph) << "\"/>\n";
  for (double v : ya.ticks) svg << "<line x1=\"" << num(left) << "\" y1=\"" << num(py(v)) << "\" x2=\""
                                << num(left + pw) << "\" y2=\"" << num(py(v)) << "\"/>\n";
  svg << "</g>\n";
  svg << "<rect x=\"" << num(left) << "\" y=\"" << num(top) << "\" width=\"" << num(pw) << "\" height=\"" << num(ph)
      << "\" fill=\"none\" stroke=\"#333333\"/>\n";
  svg << "<g fill=\"#333333\">\n";
  for (double v : xa.ticks) {
    svg << "<line x1=\"" << num(px(v)) << "\" y1=\"" << num(top + ph) << "\" x2=\"" << num(px(v)) << "\" y2=\""
        << num(top + ph + 4) << "\" stroke=\"#333333\"/>";
    svg << "<text x=\"" << num(px(v)) << "\" y=\"" << num(top + ph + 16) << "\" text-anchor=\"middle\">"
        << xml_escape(tick_label(v, xa.spacing, false)) << "</text>\n";
  }
  for (double v : ya.ticks) {
    svg << "<line x1=\"" << num(left - 4) << "\" y1=\"" << num(py(v)) << "\" x2=\"" << num(left) << "\" y2=\""
        << num(py(v)) << "\" stroke=\"#333333\"/>";
    svg << "<text x=\"" << num(left - 7) << "\" y=\"" << num(py(v) + 4) << "\" text-anchor=\"end\">"
        << xml_escape(tick_label(v, ya.spacing, ya.log)) << "</text>\n";
  }
  svg << "</g>\n";
  svg << "<text x=\"" << num(left + pw / 2) << "\" y=\"" << num(top + ph + 34) << "\" text-anchor=\"middle\" "
      << "font-size=\"12\">" << xml_escape(o.x_label) << "</text>\n";
  svg << "<text transform=\"translate(14," << num(top + ph / 2) << ") rotate(-90)\" text-anchor=\"middle\" "
      << "font-size=\"12\">" << xml_escape(o.y_label) << "</text>\n";

  // Thresholds, then the series, clipped to the plot area.
  svg << "<g clip-path=\"url(#" << clip_id << ")\">\n";
  for (const auto& t : o.thresholds) {
    if (!std::isfinite(t.value) || (!t.vertical && o.log_y && t.value <= 0)) continue;
    const std::string colour = xml_escape(t.color);
    if (t.vertical) {
      svg << "<line x1=\"" << num(px(t.value)) << "\" y1=\"" << num(top) << "\" x2=\"" << num(px(t.value))
          << "\" y2=\"" << num(top + ph) << "\" stroke=\"" << colour << "\" stroke-dasharray=\"6 4\"/>\n";
      if (!t.label.empty()) {
        // At the foot of the line (CDFs and step plots are busy at the top), on the side with room.
        const bool right_half = xa.frac(t.value) > 0.5;
        svg << "<text x=\"" << num(px(t.value) + (right_half ? -4 : 4)) << "\" y=\"" << num(top + ph - 6)
            << "\" text-anchor=\"" << (right_half ? "end" : "start") << "\" fill=\"" << colour << "\">"
            << xml_escape(t.label) << "</text>\n";
      }
    } else {
      svg << "<line x1=\"" << num(left) << "\" y1=\"" << num(py(t.value)) << "\" x2=\"" << num(left + pw)
          << "\" y2=\"" << num(py(t.value)) << "\" stroke=\"" << colour << "\" stroke-dasharray=\"6 4\"/>\n";
      if (!t.label.empty()) {
        svg << "<text x=\"" << num(t.label_left ? left + 4 : left + pw - 4) << "\" y=\"" << num(py(t.value) - 4)
            << "\" text-anchor=\"" << (t.label_left ? "start" : "end") << "\" fill=\"" << colour << "\">"
            << xml_escape(t.label) << "</text>\n";
      }
    }
  }
  std::vector<std::string> colours;
  for (std::size_t k = 0; k < series.size(); ++k) {
    const auto& s = series[k];
    const std::string colour = xml_escape(s.color.empty() ? kPalette[k % std::size(kPalette)] : s.color);
    colours.push_back(colour);
    auto usable = [&](std::size_t i) { return std::isfinite(s.y[i]) && (!o.log_y || s.y[i] > 0); };
    if (s.style != SeriesStyle::kMarkers) {
      // One polyline per run of usable points.
      std::ostringstream points;
      int count = 0;
      auto flush = [&] {
        if (count >= 2) {
          svg << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1.6\""
              << (s.dashed ? " stroke-dasharray=\"5 3\"" : "") << " points=\"" << points.str() << "\"/>\n";
        }
        points.str("");
        count = 0;
      };
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!usable(i)) {
          flush();
          continue;
        }
        if (s.style == SeriesStyle::kSteps && count > 0) {
          points << num(px(s.x[i])) << "," << num(py(s.y[i - 1])) << " ";
          ++count;
        }
        points << num(px(s.x[i])) << "," << num(py(s.y[i])) << " ";
        ++count;
      }
      flush();
    }
    if (s.style == SeriesStyle::kLineAndMarkers || s.style == SeriesStyle::kMarkers) {
      svg << "<g fill=\"" << colour << "\">";
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (usable(i)) svg << "<circle cx=\"" << num(px(s.x[i])) << "\" cy=\"" << num(py(s.y[i])) << "\" r=\"2.6\"/>";
      }
      svg << "</g>\n";
    }
  }
  svg << "</g>\n";

  if (legend) {
    const double lx = left + pw + 10.0;
    const double row = 16.0;
    svg << "<g>\n<rect x=\"" << num(lx) << "\" y=\"" << num(top) << "\" width=\"" << num(legend_w) << "\" height=\""
        << num(8.0 + row * static_cast<double>(series.size())) << "\" fill=\"#ffffff\" stroke=\"#cccccc\"/>\n";
    for (std::size_t k = 0; k < series.size(); ++k) {
      const double y = top + 12.0 + row * static_cast<double>(k);
      svg << "<line x1=\"" << num(lx + 6) << "\" y1=\"" << num(y) << "\" x2=\"" << num(lx + 24) << "\" y2=\"" << num(y)
          << "\" stroke=\"" << colours[k] << "\" stroke-width=\"2\""
          << (series[k].dashed ? " stroke-dasharray=\"5 3\"" : "") << "/>";
      // Names too long for the legend's share of the width are cut with an ellipsis.
      std::string name = series[k].name;
      const auto fits = static_cast<std::size_t>(std::max(4.0, (legend_w - 34.0) / kCharWidthPx));
      if (name.size() > fits) {
        std::size_t cut = fits - 3;
        while (cut > 0 && (static_cast<unsigned char>(name[cut]) & 0xC0) == 0x80) --cut;  // whole UTF-8 characters
        name = name.substr(0, cut) + "...";
      }
      svg << "<text x=\"" << num(lx + 29) << "\" y=\"" << num(y + 4) << "\">" << xml_escape(name) << "</text>\n";
    }
    svg << "</g>\n";
  }
  if (hidden_nonpositive > 0) {
    svg << "<text x=\"" << num(left) << "\" y=\"" << num(o.height_px - 6.0) << "\" fill=\"#666666\">"
        << hidden_nonpositive << " point" << (hidden_nonpositive == 1 ? "" : "s")
        << " with y &lt;= 0 not shown (log scale)</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace loupe::assembly
