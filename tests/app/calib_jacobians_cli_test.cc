// `loupe calib jacobians` as a user runs it: its options, and the errors that name what is wrong.
// (The run itself, with its figures against the truth, is tested in
// tests/assembly/gl/jacobian_calibration_run_test.cc; one full command run takes minutes of
// rendering, so it is not repeated here.)
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "run_loupe.h"

namespace {

std::string source_dir() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return dir != nullptr ? dir : LOUPE_SOURCE_DIR_FALLBACK;
}

TEST(CalibJacobiansCli, HelpListsTheOptions) {
  const auto r = loupe::testing::run_loupe("calib jacobians --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* opt : {"--bench", "--out", "--simulate", "--hardware", "--moves-per-direction", "--no-validate"}) {
    EXPECT_NE(r.output.find(opt), std::string::npos) << opt << "\n" << r.output;
  }
}

TEST(CalibJacobiansCli, MissingBenchFileIsNamed) {
  const auto out = std::filesystem::temp_directory_path() / "loupe_jac_cli_missing.yml";
  const auto r = loupe::testing::run_loupe("calib jacobians --bench /nonexistent/bench.json --out " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/bench.json"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CalibJacobiansCli, HardwareNeedsAHardwareSection) {
  const auto out = std::filesystem::temp_directory_path() / "loupe_jac_cli_hw.yml";
  const auto r = loupe::testing::run_loupe("calib jacobians --hardware --bench '" + source_dir() +
                                           "/assets/benches/paper000.json' --out " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("hardware"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CalibJacobiansCli, RefusesAPlanTooShortToFit) {
  const auto out = std::filesystem::temp_directory_path() / "loupe_jac_cli_short.yml";
  const auto r = loupe::testing::run_loupe("calib jacobians --moves-per-direction 1 --bench '" + source_dir() +
                                           "/assets/benches/paper000.json' --out " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("moves per direction"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
