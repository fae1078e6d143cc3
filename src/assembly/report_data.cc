#include "assembly/report_data.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "core/build_info.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::assembly {

namespace {

constexpr const char* kColours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b",
                                    "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

std::string format(double v) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

template <typename T>
void add_unique(std::vector<std::string>& names, const std::vector<std::pair<std::string, T>>& items) {
  for (const auto& [name, value] : items) {
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  }
}

template <typename T>
const T* find_value(const std::vector<std::pair<std::string, T>>& items, const std::string& name) {
  for (const auto& [n, v] : items) {
    if (n == name) return &v;
  }
  return nullptr;
}

}  // namespace

std::string unit_of(const std::string& name) {
  for (const char* unit : {"deg", "um", "px", "mm", "rad"}) {
    const std::string suffix = std::string("_") + unit;
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      return unit;
    }
  }
  return "";
}

int ProcedureSummary::total_steps() const {
  int total = 0;
  for (const auto& [stage, steps] : stage_steps) total += steps;
  return total;
}

nlohmann::json run_summary_json(const RunReport& report) {
  nlohmann::json procedures = nlohmann::json::array();
  bool all = !report.procedures.empty();
  for (const auto& p : report.procedures) {
    all = all && p.success;
    nlohmann::json stages = nlohmann::json::object();
    for (const auto& [stage, steps] : p.stage_steps) stages[stage] = steps;
    nlohmann::json errors = nlohmann::json::object();
    for (const auto& [name, value] : p.final_errors) {
      errors[name] = std::isfinite(value) ? nlohmann::json(value) : nlohmann::json();
    }
    nlohmann::json j = {{"procedure", p.procedure}, {"success", p.success}, {"steps", p.total_steps()},
                        {"stage_steps", stages},    {"final_errors", errors}};
    if (!p.reason.empty()) j["reason"] = p.reason;
    if (!p.extra.is_null()) {
      if (!p.extra.is_object()) throw Error("run report: extra of " + p.procedure + " must be an object");
      for (auto it = p.extra.begin(); it != p.extra.end(); ++it) j[it.key()] = it.value();
    }
    procedures.push_back(j);
  }
  return {{"title", report.title}, {"loupe", loupe_build_json()}, {"success", all}, {"procedures", procedures}};
}

HtmlTable steps_and_errors_table(const std::vector<ProcedureSummary>& rows, const std::string& caption) {
  std::vector<std::string> stages, errors;
  for (const auto& r : rows) {
    add_unique(stages, r.stage_steps);
    add_unique(errors, r.final_errors);
  }
  HtmlTable t;
  t.caption = caption;
  t.header.push_back("procedure");
  t.groups.push_back({"", 1});
  if (!stages.empty()) {
    t.groups.push_back({"Steps", static_cast<int>(stages.size()) + 1});
    t.header.insert(t.header.end(), stages.begin(), stages.end());
    t.header.push_back("all");
  }
  if (!errors.empty()) {
    t.groups.push_back({"Final errors (against the truth)", static_cast<int>(errors.size())});
    t.header.insert(t.header.end(), errors.begin(), errors.end());
  }
  t.groups.push_back({"", 1});
  t.header.push_back("result");
  for (const auto& r : rows) {
    std::vector<std::string> row = {r.procedure};
    if (!stages.empty()) {
      for (const auto& s : stages) {
        const int* v = find_value(r.stage_steps, s);
        row.push_back(v ? std::to_string(*v) : "-");
      }
      row.push_back(r.stage_steps.empty() ? "-" : std::to_string(r.total_steps()));
    }
    for (const auto& e : errors) {
      const double* v = find_value(r.final_errors, e);
      row.push_back(v ? format(*v) : "-");
    }
    row.push_back(r.success ? "succeeded" : "failed" + (r.reason.empty() ? "" : ": " + r.reason));
    t.rows.push_back(row);
    t.row_class.push_back(r.success ? "ok" : "bad");
  }
  return t;
}

HtmlReport run_report_html(const RunReport& report) {
  HtmlReport page(report.title);
  for (const auto& note : report.notes) page.paragraph(note);
  if (!report.procedures.empty()) {
    page.table(steps_and_errors_table(report.procedures, "Steps and final errors (as paper 000, Table II)"));
  }
  if (!report.plots.empty()) {
    page.heading("Errors against the control step");
    std::string current;
    for (const auto& p : report.plots) {
      if (p.procedure != current) {
        page.heading(p.procedure.empty() ? "(no procedure)" : p.procedure, 3);
        current = p.procedure;
      }
      PlotOptions options;
      options.title = p.title.empty() ? p.stage : p.title;
      options.x_label = "control step";
      options.y_label = p.y_label;
      options.integer_x = true;
      options.log_y = p.log_y;
      options.thresholds = p.thresholds;
      page.svg(render_svg_plot(p.series, options), options.title);
    }
  }
  if (!report.snapshots.empty()) {
    page.heading("Camera images before and after");
    for (const auto& s : report.snapshots) {
      page.heading(s.camera, 3);
      page.figure_row(s.images);
    }
  }
  return page;
}

void write_run_report(const std::filesystem::path& dir, const RunReport& report) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the report folder: " + ec.message());
  // The page first: it checks everything (tables, figures) before either file is written.
  const HtmlReport page = run_report_html(report);
  write_file_atomically(dir / "summary.json", run_summary_json(report).dump(2) + "\n");
  page.write(dir / "report.html");
}

std::vector<StagePlot> stage_plots_from_session(const SessionLog& log, const std::string& procedure) {
  std::vector<StagePlot> plots;
  std::map<std::pair<std::string, std::string>, std::size_t> plot_of;  // (stage, unit) -> plot
  // Within a plot: name -> (estimated series, true series or npos).
  std::vector<std::map<std::string, std::pair<std::size_t, std::size_t>>> series_of;
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  for (const SessionRecord* r : log.of_kind(record_kind::kEstimate, procedure)) {
    if (!r->payload.contains("errors") || !r->payload["errors"].is_object()) continue;
    const nlohmann::json* truth_errors = nullptr;
    if (r->truth && r->truth->is_object() && r->truth->contains("errors") && (*r->truth)["errors"].is_object()) {
      truth_errors = &(*r->truth)["errors"];
    }
    for (auto it = r->payload["errors"].begin(); it != r->payload["errors"].end(); ++it) {
      if (!it.value().is_number()) continue;
      const std::string& name = it.key();
      const std::string unit = unit_of(name);
      const auto key = std::make_pair(r->context.stage, unit);
      auto p = plot_of.find(key);
      if (p == plot_of.end()) {
        StagePlot plot;
        plot.procedure = procedure;
        plot.stage = r->context.stage;
        plot.title = (r->context.stage.empty() ? std::string("errors") : r->context.stage) +
                     (unit.empty() ? "" : " (" + unit + ")");
        plot.y_label = unit.empty() ? "error" : "error (" + unit + ")";
        plots.push_back(plot);
        series_of.emplace_back();
        p = plot_of.emplace(key, plots.size() - 1).first;
      }
      StagePlot& plot = plots[p->second];
      auto& index = series_of[p->second];
      auto s = index.find(name);
      if (s == index.end()) {
        PlotSeries est;
        est.name = name;
        est.color = kColours[index.size() % std::size(kColours)];
        plot.series.push_back(est);
        s = index.emplace(name, std::make_pair(plot.series.size() - 1, kNone)).first;
      }
      const double step = r->context.step;
      plot.series[s->second.first].x.push_back(step);
      plot.series[s->second.first].y.push_back(it.value().get<double>());
      if (truth_errors && truth_errors->contains(name) && (*truth_errors)[name].is_number()) {
        if (s->second.second == kNone) {
          PlotSeries truth;
          truth.name = name + " (true)";
          truth.color = plot.series[s->second.first].color;
          truth.dashed = true;
          truth.style = SeriesStyle::kLine;
          plot.series.push_back(truth);
          s->second.second = plot.series.size() - 1;
        }
        plot.series[s->second.second].x.push_back(step);
        plot.series[s->second.second].y.push_back((*truth_errors)[name].get<double>());
      }
    }
  }
  return plots;
}

std::vector<std::pair<std::string, int>> stage_steps_from_session(const SessionLog& log, const std::string& procedure) {
  std::vector<std::pair<std::string, int>> out;
  int entered_at = 0;
  int last_step = -1;
  bool finished = false;
  for (const auto& r : log.records) {
    if (r.context.procedure != procedure || finished) continue;
    last_step = std::max(last_step, r.context.step);
    if (r.kind == record_kind::kStage) {
      if (!out.empty()) out.back().second = r.context.step - entered_at;
      out.emplace_back(r.context.stage, 0);
      entered_at = r.context.step;
    } else if (r.kind == record_kind::kResult || r.kind == record_kind::kFault) {
      finished = true;
    }
  }
  // The last stage ran up to the final record (or, after a crash, the last one written).
  if (!out.empty()) out.back().second = last_step - entered_at + 1;
  return out;
}

RunReport run_report_of_session(const SessionLog& log, const std::string& title) {
  RunReport report;
  report.title = title;
  std::vector<std::string> procedures;
  for (const SessionRecord& r : log.records) {
    const std::string& p = r.context.procedure;
    if (!p.empty() && std::find(procedures.begin(), procedures.end(), p) == procedures.end()) procedures.push_back(p);
  }
  report.notes.push_back("Made from the session " + log.folder.string() + " (" + std::to_string(log.records.size()) +
                         " records).");
  if (!log.ended_cleanly) {
    report.notes.push_back(std::string("The session ends without its end record: the process stopped mid-run") +
                           (log.truncated_last_line ? " while it wrote its last line, which was dropped." : ".") +
                           " Everything up to the last whole record is here.");
  }
  for (const std::string& procedure : procedures) {
    const auto results = log.of_kind(record_kind::kResult, procedure);
    const auto faults = log.of_kind(record_kind::kFault, procedure);
    const bool success = !results.empty();
    std::string reason;
    if (!success && !faults.empty()) {
      const nlohmann::json& payload = faults.back()->payload;
      reason = payload.contains("reason") && payload["reason"].is_string() ? payload["reason"].get<std::string>()
                                                                             : payload.dump();
    } else if (!success) {
      reason = "cut short: the session ends before the procedure finished";
    }
    RunReport one = run_report_from_session(log, procedure, success, reason, title);
    report.procedures.push_back(one.procedures.front());
    for (auto& plot : one.plots) report.plots.push_back(std::move(plot));
  }
  return report;
}

RunReport run_report_from_session(const SessionLog& log, const std::string& procedure, bool success,
                                  const std::string& reason, const std::string& title) {
  RunReport report;
  report.title = title;
  ProcedureSummary summary;
  summary.procedure = procedure;
  summary.success = success;
  summary.reason = reason;
  summary.stage_steps = stage_steps_from_session(log, procedure);
  summary.extra["session"] = log.folder.string();
  report.procedures.push_back(summary);
  report.plots = stage_plots_from_session(log, procedure);
  return report;
}

}  // namespace loupe::assembly
