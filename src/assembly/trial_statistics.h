#pragma once
// Statistics of Monte-Carlo trials (issue 6 §5): per-trial records of named scalars, success and
// failure reason; percentiles, success rate; DIR/summary.json with exactly the keys the issue asks
// for (align000: n, success_rate, orientation_error_deg {p50, p95, max}, position_error_um
// {p50, p95, max}, steps {p50, max}; peg002: n, success_rate, registration_error_px {p50, p95},
// lateral_error_um {p50, p95}) and DIR/report.html with an empirical CDF of each error.
//
// Percentiles are the linear interpolation between order statistics (Hyndman & Fan type 7, the
// default of NumPy, R and Excel's PERCENTILE.INC): for n sorted values x[0..n-1], the p-th
// percentile is x[i] + f (x[i+1] - x[i]) with h = (n - 1) p / 100, i = floor(h), f = h - i; p0 is
// the minimum and p100 the maximum.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace loupe {
class JsonNode;
}

namespace loupe::assembly {

struct TrialRecord {
  int index = 0;
  std::uint64_t seed = 0;
  bool success = false;
  std::string failure_reason;  // empty when it succeeded
  std::string stage;           // the stage the trial ended in (where it failed, when it failed)
  // Named results with their units in the name: "orientation_error_deg", "steps", ... A failed
  // trial may have some (its errors at the moment it stopped) or none.
  std::map<std::string, double> scalars;
};

nlohmann::json to_json(const TrialRecord& trial);
// The record to_json wrote (a null scalar reads back as NaN). Throws loupe::Error naming the file,
// the key and what is missing or of the wrong type.
TrialRecord trial_record_from_json(const JsonNode& j);

// A failure's reason with its measured numbers replaced by "#" and its parenthesised details
// dropped, so that failures of one kind count together: "could not locate A in C3: 1 of 2
// predicted lines agree (L_3a4: 1 edges, ...)" -> "could not locate A in C3: # of # predicted
// lines agree"; "motion fault (insert): contact" -> "motion fault: contact". Numbers that are part
// of a name (C3, L_3a4, CCD-3) are kept.
std::string failure_kind(const std::string& reason);

// The p-th percentile (0 <= p <= 100, type 7 above) of the finite values; NaN when there are none.
// Throws loupe::Error for p outside [0, 100].
double percentile(std::vector<double> values, double p);
double success_rate(const std::vector<TrialRecord>& trials);  // 0 for no trials

// One scalar to summarise, and which statistics of it: "pNN" (any percentile, e.g. "p50",
// "p95", "p99.9"), "max", "min", "mean", "n" (how many trials had a finite value).
struct SummaryField {
  std::string scalar;
  std::vector<std::string> stats = {"p50", "p95", "max"};
  std::string label;  // for the report: "orientation error (deg)"; default: the scalar's name
  // A target on one of the stats (e.g. p95 <= 0.02 deg), shown in the report and in
  // summary.json under "targets".
  std::optional<double> target;
  std::string target_stat = "p95";
};

struct TrialSummaryOptions {
  std::string title = "Monte-Carlo trials";
  std::string procedure;  // written as "procedure" when not empty
  std::vector<SummaryField> fields;
  // A target on the success rate (issue 6: 1.0), shown like the fields' targets.
  std::optional<double> min_success_rate;
  // Extra keys merged into summary.json (seed, bench, um_per_px, ...).
  nlohmann::json extra = nlohmann::json::object();
  // Also write every trial into summary.json under "trials".
  bool include_trials = true;
};

// The fields issue 6 §5 asks for, with the issue's targets.
std::vector<SummaryField> align000_summary_fields();
std::vector<SummaryField> peg002_summary_fields();

// The value of one statistic ("p95", "max", ...) of one scalar over the trials that have it.
// Throws loupe::Error naming an unknown statistic.
double trial_statistic(const std::vector<TrialRecord>& trials, const std::string& scalar, const std::string& stat);

// {"n": ..., "success_rate": ..., "<scalar>": {"<stat>": ...}, ..., "failures": [...],
// "failures_by_stage": {"<stage>": {"n": ..., "kinds": {"<failure_kind>": count}}}, ...}.
// A statistic with no finite value is null.
nlohmann::json trial_summary_json(const std::vector<TrialRecord>& trials, const TrialSummaryOptions& options);

// Writes DIR/summary.json and DIR/report.html (summary table, targets met or not, a CDF plot of
// each field, failures with their reasons, and every trial). Creates DIR. Both atomically.
void write_trials_report(const std::filesystem::path& dir, const std::vector<TrialRecord>& trials,
                         const TrialSummaryOptions& options);

}  // namespace loupe::assembly
