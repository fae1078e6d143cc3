#include "assembly/trial_statistics.h"

#include <algorithm>
#include <cctype>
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
  if (!t.stage.empty()) j["stage"] = t.stage;
  return j;
}

TrialRecord trial_record_from_json(const JsonNode& j) {
  TrialRecord t;
  t.index = j.at("index").as_int();
  if (t.index < 0) j.at("index").fail("a trial's index must be >= 0");
  const JsonNode seed = j.at("seed");
  if (!seed.raw().is_number_unsigned()) seed.fail("expected an unsigned integer (a trial's seed)");
  t.seed = seed.raw().get<std::uint64_t>();
  t.success = j.at("success").as_bool();
  t.failure_reason = j.get_string("failure_reason", "");
  t.stage = j.get_string("stage", "");
  const JsonNode scalars = j.at("scalars");
  for (const std::string& k : scalars.keys()) {
    const JsonNode v = scalars.at(k);
    t.scalars[k] = v.raw().is_null() ? kNaN : v.as_double();
  }
  return t;
}

std::string failure_kind(const std::string& reason) {
  // The details in parentheses are the measurement's, not the kind's: " (...)" groups go (to the
  // end when one is not closed).
  std::string text;
  int depth = 0;
  for (std::size_t i = 0; i < reason.size(); ++i) {
    if (depth == 0 && reason[i] == ' ' && i + 1 < reason.size() && reason[i + 1] == '(') continue;
    if (reason[i] == '(' && (depth > 0 || (i > 0 && reason[i - 1] == ' '))) ++depth;
    if (depth == 0) text += reason[i];
    if (reason[i] == ')' && depth > 0) --depth;
  }
  auto digit = [&](std::size_t i) { return i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])); };
  auto name_char = [&](std::size_t i) {
    const auto c = static_cast<unsigned char>(text[i]);
    return std::isalnum(c) || c == '_' || c == '-';
  };
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const bool number_starts = digit(i) || (text[i] == '.' && digit(i + 1));
    if (!number_starts || (i > 0 && name_char(i - 1) && !(text[i - 1] == '-' && (i < 2 || text[i - 2] == ' ')))) {
      out += text[i++];
      continue;
    }
    if (i > 0 && text[i - 1] == '-') out.pop_back();  // a sign, not a name's hyphen
    while (digit(i) || (i < text.size() && text[i] == '.')) ++i;
    if (i < text.size() && (text[i] == 'e' || text[i] == 'E') &&
        (digit(i + 1) || ((text[i + 1] == '-' || text[i + 1] == '+') && digit(i + 2)))) {
      i += 2;
      while (digit(i)) ++i;
    }
    out += '#';
  }
  return out;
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
  std::map<std::string, std::map<std::string, int>> kinds_by_stage;
  for (const auto& t : trials) {
    if (t.success) continue;
    const std::string kind = failure_kind(t.failure_reason.empty() ? "(no reason given)" : t.failure_reason);
    ++kinds_by_stage[t.stage.empty() ? "(no stage given)" : t.stage][kind];
  }
  nlohmann::json by_stage = nlohmann::json::object();
  for (const auto& [stage, kinds] : kinds_by_stage) {
    int n = 0;
    for (const auto& [kind, count] : kinds) n += count;
    by_stage[stage] = {{"n", n}, {"kinds", kinds}};
  }
  j["failures_by_stage"] = by_stage;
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
    HtmlTable kinds;
    kinds.caption = "By stage and kind (numbers in the reasons left out)";
    kinds.header = {"stage", "kind", "trials"};
    for (const auto& [stage, entry] : summary["failures_by_stage"].items()) {
      for (const auto& [kind, count] : entry["kinds"].items()) {
        kinds.rows.push_back({stage, kind, std::to_string(count.get<int>())});
      }
    }
    report.table(kinds);
    HtmlTable ft;
    ft.header = {"trial", "seed", "stage", "reason"};
    for (const auto* t : failed) {
      ft.rows.push_back({std::to_string(t->index), std::to_string(t->seed), t->stage, t->failure_reason});
    }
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
