// `loupe run --procedure peg002` and `loupe trials --procedure peg002` as a user runs them: paper
// 002's peg-in-hole on the simulated bench at a chosen CCD-3 resolution, the session, report.html
// and summary.json with the keys issue 6 asks for; bad arguments refused.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/run_loupe.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in.good()) << file;
  return in.good() ? nlohmann::json::parse(in) : nlohmann::json();
}

TEST(Peg002Cli, RunInsertsThePegAndReports) {
  const fs::path out = fs::temp_directory_path() / ("loupe_peg002_run_cli_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const auto r = testing::run_loupe("run --procedure peg002 --seed 2 --um-per-px 3 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("peg002: inserted"));
  EXPECT_THAT(r.output, HasSubstr("lateral error at insertion vs truth"));
  const nlohmann::json s = read_json(out / "summary.json");
  ASSERT_EQ(s["procedures"].size(), 1u);
  const auto& p = s["procedures"][0];
  EXPECT_EQ(p["procedure"], "peg002");
  EXPECT_TRUE(p["success"].get<bool>());
  EXPECT_LT(p["final_errors"]["lateral_error_um"].get<double>(), 10.0);
  EXPECT_EQ(p["um_per_px"].get<double>(), 3.0);
  EXPECT_TRUE(fs::exists(out / "report.html"));
  EXPECT_TRUE(fs::exists(out / "peg002_session" / "log.jsonl"));
  EXPECT_TRUE(fs::exists(out / "peg002_session" / "bench.json"));
  fs::remove_all(out);
}

// Two shards of a run of two trials, each on its own bench, then merged as a lab's batch
// scheduler would (the merge is shown equal to the unsharded run in tests/assembly/trial_shards_test.cc).
TEST(Peg002Cli, TrialsInTwoShardsMergeIntoTheIssuesSummary) {
  const fs::path out = fs::temp_directory_path() / ("loupe_peg002_trials_cli_" + std::to_string(::getpid()));
  fs::remove_all(out);
  std::vector<nlohmann::json> shard_trials;
  for (int k = 1; k <= 2; ++k) {
    const fs::path dir = out / ("shard" + std::to_string(k));
    const auto r = testing::run_loupe("trials --procedure peg002 --n 2 --seed 5 --um-per-px 5 --quiet --shard " +
                                      std::to_string(k) + "/2 --out '" + dir.string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("peg002: 1 trials (shard " + std::to_string(k) + "/2 of 2) at 5 um/px"));
    const nlohmann::json s = read_json(dir / "summary.json");
    EXPECT_EQ(s["n"].get<int>(), 1);
    EXPECT_EQ(s["shard"], std::to_string(k) + "/2");
    EXPECT_TRUE(s["bench_per_trial"].get<bool>());
    ASSERT_EQ(s["trials"].size(), 1u);
    EXPECT_EQ(s["trials"][0]["index"].get<int>(), k - 1);
    shard_trials.push_back(s["trials"][0]);
  }
  auto r = testing::run_loupe("trials merge '" + (out / "shard1").string() + "' --out '" + (out / "all").string() + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("missing shard 2/2"));
  EXPECT_FALSE(fs::exists(out / "all" / "summary.json"));
  r = testing::run_loupe("trials merge '" + (out / "shard2").string() + "' '" + (out / "shard1").string() + "' --out '" +
                         (out / "all").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("peg002: 2 trials at 5 um/px"));
  const nlohmann::json s = read_json(out / "all" / "summary.json");
  EXPECT_EQ(s["procedure"], "peg002");
  EXPECT_EQ(s["n"].get<int>(), 2);
  EXPECT_FALSE(s.contains("shard"));
  EXPECT_EQ(s["um_per_px"].get<double>(), 5.0);
  EXPECT_TRUE(s["success_rate"].is_number());
  EXPECT_TRUE(s["failures_by_stage"].is_object());
  for (const char* key : {"registration_error_px", "lateral_error_um"}) {
    ASSERT_TRUE(s.contains(key)) << key;
    EXPECT_TRUE(s[key].contains("p50")) << key;
    EXPECT_TRUE(s[key].contains("p95")) << key;
  }
  ASSERT_EQ(s["trials"].size(), 2u);
  EXPECT_EQ(s["trials"][0], shard_trials[0]);
  EXPECT_EQ(s["trials"][1], shard_trials[1]);
  EXPECT_NE(s["trials"][0]["seed"], s["trials"][1]["seed"]);
  EXPECT_TRUE(fs::exists(out / "all" / "report.html"));
  fs::remove_all(out);
}

TEST(Peg002Cli, RefusesResolutionsOutsideTheZoomRange) {
  auto r = testing::run_loupe("run --procedure peg002 --um-per-px 2 --out /tmp/loupe_peg002_cli_unused");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--um-per-px"));
  r = testing::run_loupe("trials --procedure peg002 --n 1 --um-per-px 6 --out /tmp/loupe_peg002_cli_unused");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--um-per-px"));
}

}  // namespace
}  // namespace loupe
