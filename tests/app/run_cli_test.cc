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
