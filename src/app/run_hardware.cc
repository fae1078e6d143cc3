// `loupe run --bench FILE` on a bench file with a "hardware" section: the bench's procedure on the
// real drivers, with the calibration set it needs (--calibration), through the same procedure
// interface, session and report as the simulated run. Refused, saying what is missing, before
// anything moves when the calibration is not there.
#include "app/run_hardware.h"

#include <iostream>

#include "assembly/report_data.h"
#include "assembly/session_replay.h"
#include "assembly/workstation_bench.h"
#include "render/egl_context.h"

namespace loupe::app {

bool run_on_hardware(const assembly::WorkstationBenchOptions& options, const std::filesystem::path& out,
                     int max_steps) {
  // The bench's cameras do not render, but the workstation bench is built on a context (the
  // simulated one needs it): a headless one suffices.
  auto context = EglContext::create();
  auto bench = assembly::open_workstation_bench(options, *context);
  const std::string name = bench->paper_procedure();
  std::filesystem::create_directories(out);
  const std::filesystem::path session_dir = out / (name + "_session");
  assembly::SessionOptions so;
  so.overwrite = true;
  std::unique_ptr<assembly::Procedure> procedure;
  {
    assembly::Session session(session_dir, so);
    session.copy_bench_file(bench->config().file);
    if (!bench->calibration_file().empty()) session.copy_calibration_file(bench->calibration_file());
    try {
      procedure = bench->make_procedure(name, &session);  // throws saying which calibration is missing
    } catch (...) {
      session.close();  // refused before anything moved: no session is left for it
      std::error_code ignored;
      std::filesystem::remove_all(session_dir, ignored);
      throw;
    }
    std::cerr << name << ": running on the hardware bench '" << bench->bench().name() << "'\n";
    while (!assembly::is_finished(procedure->state()) && procedure->steps() < max_steps) procedure->step();
    if (!assembly::is_finished(procedure->state())) {
      procedure->abort("did not finish within " + std::to_string(max_steps) + " steps");
    }
    session.close();
  }
  const bool success = procedure->state() == assembly::ProcedureState::kSucceeded;
  const assembly::RunReport report = assembly::run_report_from_session(
      assembly::read_session(session_dir), name, success, procedure->reason(), "loupe run (hardware)");
  assembly::write_run_report(out, report);
  std::cout << name << ": " << (success ? "succeeded" : "FAILED") << " in " << procedure->steps()
            << " steps on the hardware bench\n";
  if (!success) std::cout << "  reason: " << procedure->reason() << "\n";
  return success;
}

}  // namespace loupe::app
