#include "assembly/trial_statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "assembly/html_report.h"
#include "assembly/svg_plot.h"
#include "core/build_info.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::assembly {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> values_of(const std::vector<TrialRecord>& trials, const std::string& scalar) {
  std::vector<double> out;
  for (const auto& t : trials) {
    const auto it = t.scalars.find(scalar);
    if (it != t.scalars.end() && std::isfinite(it->second)) out.push_back(it->second);
  }
  return out;
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string format(double v, int digits = 4) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

bool target_met(const std::vector<TrialRecord>& trials, const SummaryField& f) {
  const double v = trial_statistic(trials, f.scalar, f.target_stat);
  return f.target && std::isfinite(v) && v <= *f.target;
}

}  // namespace

nlohmann::json to_json(const TrialRecord& t) {
  nlohmann::json scalars = nlohmann::json::object();
  for (const auto& [k, v] : t.scalars) scalars[k] = number_or_null(v);
  nlohmann::json j = {{"index", t.index}, {"seed", t.seed}, {"success", t.success}, {"scalars", scalars}};
  if (!t.failure_reason.empty()) j["failure_reason"] = t.failure_reason;
  return j;
}

double percentile(std::vector<double> values, double p) {
  if (!(p >= 0.0 && p <= 100.0)) throw Error("percentile: p = " + format(p) + " is outside [0, 100]");
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
               values.end());
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double h = (static_cast<double>(values.size()) - 1.0) * p / 100.0;
  const auto i = static_cast<std::size_t>(std::floor(h));
  if (i + 1 >= values.size()) return values.back();
  const double f = h - static_cast<double>(i);
  return values[i] + f * (values[i + 1] - values[i]);
}

double success_rate(const std::vector<TrialRecord>& trials) {
  if (trials.empty()) return 0.0;
  const auto ok = std::count_if(trials.begin(), trials.end(), [](const TrialRecord& t) { return t.success; });
  return static_cast<double>(ok) / static_cast<double>(trials.size());
}

double trial_statistic(const std::vector<TrialRecord>& trials, const std::string& scalar, const std::string& stat) {
  const std::vector<double> v = values_of(trials, scalar);
  if (stat == "n") return static_cast<double>(v.size());
  if (stat == "max") return v.empty() ? kNaN : *std::max_element(v.begin(), v.end());
  if (stat == "min") return v.empty() ? kNaN : *std::min_element(v.begin(), v.end());
  if (stat == "mean") {
    return v.empty() ? kNaN : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  }
  if (stat.size() >= 2 && stat[0] == 'p') {
    std::size_t used = 0;
    double p = kNaN;
    try {
      p = std::stod(stat.substr(1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == stat.size() - 1 && p >= 0.0 && p <= 100.0) return percentile(v, p);
  }
  throw Error("trial statistics: unknown statistic \"" + stat + "\" of " + scalar +
              " (pNN, max, min, mean or n)");
}

std::vector<SummaryField> align000_summary_fields() {
  SummaryField orientation{"orientation_error_deg", {"p50", "p95", "max"}, "orientation error (deg)", 0.02, "p95"};
  SummaryField position{"position_error_um", {"p50", "p95", "max"}, "position error (um)", 0.5, "p95"};
  SummaryField steps{"steps", {"p50", "max"}, "control steps, all stages", 12.0, "max"};
  return {orientation, position, steps};
}

std::vector<SummaryField> peg002_summary_fields() {
  SummaryField registration{"registration_error_px", {"p50", "p95"}, "registration error (px)", std::nullopt, "p95"};
  // No target of its own: issue 6 judges peg002 by its insertion success (the go/no-go compares
  // the predicted lateral error with the clearance).
  SummaryField lateral{"lateral_error_um", {"p50", "p95"}, "lateral error at insertion (um)", std::nullopt, "p95"};
  return {registration, lateral};
}

nlohmann::json trial_summary_json(const std::vector<TrialRecord>& trials, const TrialSummaryOptions& options) {
  nlohmann::json j;
  if (!options.procedure.empty()) j["procedure"] = options.procedure;
  j["loupe"] = loupe_build_json();
  j["n"] = trials.size();
  j["success_rate"] = success_rate(trials);
  j["percentile_definition"] = "linear interpolation between order statistics (Hyndman-Fan type 7)";
  nlohmann::json targets = nlohmann::json::object();
  for (const auto& f : options.fields) {
    if (f.scalar.empty()) throw Error("trial statistics: a summary field has no scalar name");
    nlohmann::json stats = nlohmann::json::object();
    for (const auto& s : f.stats) stats[s] = number_or_null(trial_statistic(trials, f.scalar, s));
    j[f.scalar] = stats;
    if (f.target) {
      targets[f.scalar] = {{"stat", f.target_stat},
                           {"max", *f.target},
                           {"value", number_or_null(trial_statistic(trials, f.scalar, f.target_stat))},
                           {"met", target_met(trials, f)}};
    }
  }
  if (options.min_success_rate) {
    targets["success_rate"] = {{"min", *options.min_success_rate},
                               {"value", success_rate(trials)},
                               {"met", !trials.empty() && success_rate(trials) >= *options.min_success_rate}};
  }
  if (!targets.empty()) j["targets"] = targets;
  nlohmann::json failures = nlohmann::json::array();
  std::map<std::string, int> reasons;
  for (const auto& t : trials) {
    if (t.success) continue;
    failures.push_back({{"index", t.index}, {"seed", t.seed}, {"reason", t.failure_reason}});
    ++reasons[t.failure_reason.empty() ? "(no reason given)" : t.failure_reason];
  }
  j["failures"] = failures;
  j["failure_reasons"] = reasons;
  if (options.include_trials) {
    nlohmann::json all = nlohmann::json::array();
    for (const auto& t : trials) all.push_back(to_json(t));
    j["trials"] = all;
  }
  if (!options.extra.is_null()) {
    if (!options.extra.is_object()) throw Error("trial statistics: extra summary keys must be an object");
    for (auto it = options.extra.begin(); it != options.extra.end(); ++it) j[it.key()] = it.value();
  }
  return j;
}

void write_trials_report(const std::filesystem::path& dir, const std::vector<TrialRecord>& trials,
                         const TrialSummaryOptions& options) {
  const nlohmann::json summary = trial_summary_json(trials, options);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the trials folder: " + ec.message());
  write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");

  HtmlReport report(options.title);
  char line[160];
  std::snprintf(line, sizeof line, "%zu trials, %zu succeeded (success rate %.1f %%).", trials.size(),
                static_cast<std::size_t>(std::count_if(trials.begin(), trials.end(),
                                                       [](const TrialRecord& t) { return t.success; })),
                100.0 * success_rate(trials));
  report.paragraph((options.procedure.empty() ? "" : "Procedure " + options.procedure + ": ") + std::string(line));
  report.paragraph("Percentiles interpolate linearly between order statistics (Hyndman-Fan type 7, as NumPy), over "
                   "the trials that report the value (failed trials included when they do).");

  HtmlTable table;
  table.caption = "Summary";
  table.header = {"quantity", "n", "p50", "p95", "max", "target", "met"};
  if (options.min_success_rate) {
    const bool met = !trials.empty() && success_rate(trials) >= *options.min_success_rate;
    table.rows.push_back({"success rate", std::to_string(trials.size()), "-", "-", "-",
                          ">= " + format(*options.min_success_rate), met ? "yes" : "no"});
    table.row_class.push_back(met ? "ok" : "bad");
  }
  for (const auto& f : options.fields) {
    const std::string label = f.label.empty() ? f.scalar : f.label;
    std::vector<std::string> row = {label,
                                    format(trial_statistic(trials, f.scalar, "n")),
                                    format(trial_statistic(trials, f.scalar, "p50")),
                                    format(trial_statistic(trials, f.scalar, "p95")),
                                    format(trial_statistic(trials, f.scalar, "max")),
                                    f.target ? f.target_stat + " <= " + format(*f.target) : "-",
                                    f.target ? (target_met(trials, f) ? "yes" : "no") : "-"};
    table.rows.push_back(row);
    table.row_class.push_back(f.target ? (target_met(trials, f) ? "ok" : "bad") : "");
  }
  report.table(table);

  report.heading("Distributions");
  for (const auto& f : options.fields) {
    const std::string label = f.label.empty() ? f.scalar : f.label;
    PlotOptions plot;
    plot.title = "CDF of " + label;
    plot.x_label = label;
    plot.y_label = "fraction of trials";
    plot.y_min = 0.0;
    plot.y_max = 1.0;
    plot.legend = false;
    // Errors and step counts are >= 0: start their axis at 0.
    if (trial_statistic(trials, f.scalar, "min") >= 0.0) plot.x_min = 0.0;
    const double p95 = trial_statistic(trials, f.scalar, "p95");
    if (std::isfinite(p95)) plot.thresholds.push_back({0.95, "95 %", false, "#888888", true});
    if (f.target) plot.thresholds.push_back({*f.target, "target " + format(*f.target), true, "#d62728"});
    report.svg(render_svg_plot({cdf_series(label, values_of(trials, f.scalar))}, plot), plot.title);
  }

  std::vector<const TrialRecord*> failed;
  for (const auto& t : trials) {
    if (!t.success) failed.push_back(&t);
  }
  if (!failed.empty()) {
    report.heading("Failures");
    HtmlTable ft;
    ft.header = {"trial", "seed", "reason"};
    for (const auto* t : failed) ft.rows.push_back({std::to_string(t->index), std::to_string(t->seed), t->failure_reason});
    report.table(ft);
  }

  report.heading("All trials");
  HtmlTable all;
  std::vector<std::string> names;
  for (const auto& t : trials) {
    for (const auto& [k, v] : t.scalars) {
      if (std::find(names.begin(), names.end(), k) == names.end()) names.push_back(k);
    }
  }
  all.header = {"trial", "seed", "success"};
  all.header.insert(all.header.end(), names.begin(), names.end());
  for (const auto& t : trials) {
    std::vector<std::string> row = {std::to_string(t.index), std::to_string(t.seed), t.success ? "yes" : "no"};
    for (const auto& n : names) {
      const auto it = t.scalars.find(n);
      row.push_back(it == t.scalars.end() ? "-" : format(it->second, 5));
    }
    all.rows.push_back(row);
    all.row_class.push_back(t.success ? "" : "bad");
  }
  report.table(all);
  report.write(dir / "report.html");
}

}  // namespace loupe::assembly
