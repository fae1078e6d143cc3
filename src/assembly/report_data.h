#pragma once
// What the report of one run holds (issue 6 §3) and how it is written: per-stage plots of errors
// against the control step (as paper 000 Fig. 13), each camera's AR images before and after (as
// paper 000 Fig. 14 and paper 002 Fig. 7), a table of steps per stage and final errors (as paper
// 000 Table II), and the same in summary.json. The plots and step counts can be rebuilt from a
// session log, so a report can be made again from a recorded session.
//
// The session convention the extraction relies on (docs/reports.md): a procedure logs its errors
// as records of kind "estimate" whose payload holds "errors": {"<name>_<unit>": value, ...} (unit
// deg, um, px or mm); on the simulated bench the record's truth holds the true errors under the
// same "errors" key. Stage changes are the "stage" records ProcedureLog writes.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "assembly/html_report.h"
#include "assembly/session_replay.h"
#include "assembly/svg_plot.h"

namespace loupe::assembly {

// One plot: some errors of one stage against the control step.
struct StagePlot {
  std::string procedure;
  std::string stage;
  std::string title;
  std::string y_label;  // with its unit: "error (deg)"
  std::vector<PlotSeries> series;  // x: control step
  std::vector<ThresholdLine> thresholds;
  bool log_y = false;
};

// A camera's images at the moments that matter ("before alignment", "after orientation", ...).
struct CameraSnapshots {
  std::string camera;
  std::vector<HtmlFigure> images;
};

// One procedure's row of the table (one line of paper 000's Table II).
struct ProcedureSummary {
  std::string procedure;
  bool success = false;
  std::string reason;  // why it failed or was aborted
  std::vector<std::pair<std::string, int>> stage_steps;       // in stage order
  std::vector<std::pair<std::string, double>> final_errors;   // "<name>_<unit>", against the truth
  nlohmann::json extra = nlohmann::json::object();            // anything else for summary.json
  int total_steps() const;
};

struct RunReport {
  std::string title = "loupe run";
  std::vector<std::string> notes;  // paragraphs under the title
  std::vector<ProcedureSummary> procedures;
  std::vector<StagePlot> plots;
  std::vector<CameraSnapshots> snapshots;
};

// {"success": all succeeded, "procedures": [{"procedure", "success", "reason", "steps",
//  "stage_steps": {...}, "final_errors": {...}, ...extra}]}.
nlohmann::json run_summary_json(const RunReport& report);
// The steps-and-errors table: a "Steps" column group (one column per stage, in first-seen order),
// an "Errors" group (one per error name) and the result; "-" where a row has no value.
HtmlTable steps_and_errors_table(const std::vector<ProcedureSummary>& rows, const std::string& caption);
// The whole page.
HtmlReport run_report_html(const RunReport& report);
// Writes DIR/summary.json and DIR/report.html (atomically; creates DIR).
void write_run_report(const std::filesystem::path& dir, const RunReport& report);

// One plot per (stage, unit) of the procedure's "estimate" records: a series per error name,
// and a dashed "<name> (true)" series where the record's truth has it. Stages in order of first
// appearance. Error names without a known unit suffix are plotted with unit "".
std::vector<StagePlot> stage_plots_from_session(const SessionLog& log, const std::string& procedure);
// Control steps per stage from the procedure's "stage" records and its final "result" or
// "fault": a stage entered at step s and left when the next one is entered at step t took t - s
// steps; the last one, ending at step e, took e - s + 1.
std::vector<std::pair<std::string, int>> stage_steps_from_session(const SessionLog& log, const std::string& procedure);

// The report of one procedure from its session (what the window and `loupe run` on a hardware
// bench write): its steps per stage and its estimates plotted, as write_run_report lays them out.
RunReport run_report_from_session(const SessionLog& log, const std::string& procedure, bool success,
                                  const std::string& reason, const std::string& title);

// The report of every procedure a session logged, in the order they first appear, as far as the
// log goes: a procedure succeeded when it logged a result, failed with the reason of its last
// fault, and otherwise was cut short (the process stopped mid-run: killed, crashed, power lost),
// which the reason and a note say, as they say a last line cut by the crash.
RunReport run_report_of_session(const SessionLog& log, const std::string& title);

// The unit of an error name from its suffix ("dtheta_x_deg" -> "deg"), or "".
std::string unit_of(const std::string& name);

}  // namespace loupe::assembly
