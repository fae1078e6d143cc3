// `loupe run --procedure align000` as a user runs it: the Jacobian calibration and paper 000's
// alignment on the simulated bench, the session, report.html and summary.json in --out, a printed
// summary, exit 0 on success; and bad arguments refused.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "app/run_loupe.h"
#include "hw/shot_simulator.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path source_dir() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return dir != nullptr ? fs::path(dir) : fs::path(LOUPE_SOURCE_DIR_FALLBACK);
}

TEST(RunCli, Align000CalibratesAlignsAndReports) {
  const fs::path out = fs::temp_directory_path() / ("loupe_run_cli_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string bench = (source_dir() / "assets/benches/paper000.json").string();
  const auto r = testing::run_loupe("run --procedure align000 --seed 2 --bench '" + bench + "' --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("align000: succeeded"));
  EXPECT_THAT(r.output, HasSubstr("final errors vs truth"));
  std::ifstream in(out / "summary.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_TRUE(s["success"].get<bool>());
  ASSERT_EQ(s["procedures"].size(), 1u);
  const auto& p = s["procedures"][0];
  EXPECT_EQ(p["procedure"], "align000");
  EXPECT_TRUE(p["final_errors"].contains("dtheta_z_deg"));
  // An end-to-end check, not the accuracy figure (that is the trials' p95, in the issue notes):
  // the levers have 10 um of clearance in the grooves.
  EXPECT_LT(std::abs(p["final_errors"]["dx_um"].get<double>()), 5.0);
  EXPECT_LT(std::abs(p["final_errors"]["dy_um"].get<double>()), 5.0);
  EXPECT_TRUE(fs::exists(out / "report.html"));
  EXPECT_TRUE(fs::exists(out / "calibration.yml"));
  EXPECT_TRUE(fs::exists(out / "align000_session" / "log.jsonl"));
  EXPECT_TRUE(fs::exists(out / "align000_session" / "bench.json"));
  std::ifstream html(out / "report.html");
  const std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_THAT(page, HasSubstr("<svg"));
  EXPECT_THAT(page, HasSubstr("data:image/png;base64,"));
  EXPECT_THAT(page, HasSubstr("coarse orientation"));
  fs::remove_all(out);
}

// A hardware bench (the SHOT simulator on a pseudo-terminal, Aravis's fake camera): without the
// calibration set its procedure needs, `loupe run` refuses before anything moves, saying so.
TEST(RunCli, OnAHardwareBenchAMissingCalibrationIsRefusedBeforeAnythingMoves) {
  hw::ShotSimulator controller;
  const fs::path dir = fs::temp_directory_path() / ("loupe_run_hw_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const nlohmann::json bench = {
      {"name", "hardware bench"},
      {"scene", (source_dir() / "assets/scenes/paper002.json").string()},
      {"stages", {{{"name", "carrier"}, {"role", "carrier"},
                   {"axes", {{{"name", "cx"}, {"type", "translation"}, {"direction", {1, 0, 0}}, {"resolution_um", 0.5},
                              {"soft_limits_mm", {-2, 2}}}}}}}},
      {"hardware",
       {{"cameras", {{{"name", "CCD-3"}, {"driver", "aravis"}, {"device", "Fake_1"}}}},
        {"axes", {{{"name", "cx"}, {"driver", "shot"}, {"port", controller.device_path()}, {"channel", 1},
                   {"pulses_per_um", 2}, {"timeout_ms", 300}}}}}}};
  std::ofstream(dir / "bench.json") << bench.dump(1);
  const auto r = testing::run_loupe("run --procedure peg002 --bench '" + (dir / "bench.json").string() + "' --out '" +
                                    (dir / "out").string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("needs a calibration set"));
  for (const auto& c : controller.received_commands()) EXPECT_THAT(c, ::testing::Not(HasSubstr("A:"))) << "moved";
  EXPECT_FALSE(fs::exists(dir / "out" / "peg002_session"));
  fs::remove_all(dir);
}

TEST(RunCli, RefusesAnUnknownProcedureAndAMissingOut) {
  auto r = testing::run_loupe("run --procedure align999 --out /tmp/x");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--procedure"));
  r = testing::run_loupe("run --procedure align000");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--out"));
}

}  // namespace
}  // namespace loupe
