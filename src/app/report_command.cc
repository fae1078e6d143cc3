// `loupe report --session DIR [--out DIR]`: the report (report.html, summary.json) of a recorded
// session folder, also of one a crash, a SIGKILL or a power cut stopped mid-run: it covers every
// record up to the last whole one and says where the session ends. Exits 0 when a report was
// written, whatever the procedures' results (summary.json has them).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <memory>

#include "app/commands.h"
#include "assembly/report_data.h"
#include "assembly/session_replay.h"

namespace loupe::app {
namespace {

struct ReportArgs {
  std::filesystem::path session;
  std::filesystem::path out;  // default: the session folder's report/
};

void run_report(const ReportArgs& a) {
  const assembly::SessionLog log = assembly::read_session(a.session);
  const assembly::RunReport report = assembly::run_report_of_session(log, "loupe report");
  const std::filesystem::path out = a.out.empty() ? a.session / "report" : a.out;
  assembly::write_run_report(out, report);
  std::cout << a.session.string() << ": " << log.records.size() << " records"
            << (log.ended_cleanly ? "" : ", cut short (no end record")
            << (log.truncated_last_line ? ", last line dropped" : "") << (log.ended_cleanly ? "" : ")") << "\n";
  for (const auto& p : report.procedures) {
    std::cout << "  " << p.procedure << ": " << (p.success ? "succeeded" : "did not succeed: " + p.reason) << "\n";
  }
  std::cout << "report: " << (out / "report.html").string() << ", summary: " << (out / "summary.json").string() << "\n";
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report", "The report of a session folder (report.html, summary.json), also of one cut short by a crash");
  cmd->add_option("--session", args->session, "A session folder (session.json, log.jsonl), as loupe run writes it")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", args->out, "Output folder (default: SESSION/report)");
  cmd->callback([args] { run_report(*args); });
}

}  // namespace loupe::app
