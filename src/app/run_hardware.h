#pragma once
// `loupe run` on a hardware bench (run_hardware.cc).
#include <filesystem>

#include "assembly/workstation_bench.h"

namespace loupe::app {

// Runs the bench's procedure to its end (or max_steps), writes the session, report.html and
// summary.json into `out`. Returns whether it succeeded. Throws loupe::Error (nothing moved)
// when the bench cannot be opened or a calibration the procedure needs is missing.
bool run_on_hardware(const assembly::WorkstationBenchOptions& options, const std::filesystem::path& out,
                     int max_steps = 500);

}  // namespace loupe::app
