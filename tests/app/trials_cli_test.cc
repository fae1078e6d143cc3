// `loupe trials` argument handling (the trials themselves run a Jacobian calibration and a whole
// procedure each: tests/app/run_cli_test.cc covers that path once, and the figures of issue 6 come
// from a real `loupe trials --n 100` run, reported in the issue).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "app/run_loupe.h"

namespace loupe {
namespace {

using ::testing::HasSubstr;

TEST(TrialsCli, RefusesBadArguments) {
  auto r = testing::run_loupe("trials --procedure align000 --n 0 --out /tmp/loupe_trials_cli_unused");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--n"));
  r = testing::run_loupe("trials --procedure align000 --n 3");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--out"));
  r = testing::run_loupe("trials --procedure align000 --n 1 --controller slow --out /tmp/loupe_trials_cli_unused");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--controller"));
  r = testing::run_loupe("trials --procedure align000 --n 1 --bench /nonexistent/bench.json --out /tmp/loupe_trials_cli_unused");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent/bench.json"));
}

}  // namespace
}  // namespace loupe
