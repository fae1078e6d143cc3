// Trials in shards: every N-th trial from the K-th with the seeds of the whole run, and shards
// written to folders, read back and merged into exactly the files the unsharded run writes.
#include "assembly/trial_shards.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "assembly/monte_carlo.h"
#include "core/error.h"

namespace loupe::assembly {
namespace {
namespace fs = std::filesystem;

std::string read_all(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A trial whose results come from its seed alone, with a failure now and then.
TrialRecord seeded_trial(int, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  TrialRecord r;
  r.success = std::uniform_real_distribution<double>(0, 1)(rng) > 0.25;
  r.stage = r.success ? "done" : "coarse orientation";
  if (!r.success) r.failure_reason = "did not converge within " + std::to_string(20 + rng() % 10) + " cycles";
  r.scalars["orientation_error_deg"] = std::uniform_real_distribution<double>(0, 0.1)(rng);
  r.scalars["position_error_um"] = std::exponential_distribution<double>(1.0)(rng);
  r.scalars["steps"] = static_cast<double>(5 + rng() % 10);
  if (!r.success) r.scalars["position_error_um"] = std::nan("");
  return r;
}

TrialSummaryOptions align_options() {
  TrialSummaryOptions o;
  o.title = "align000: shards";
  o.procedure = "align000";
  o.fields = align000_summary_fields();
  o.min_success_rate = 1.0;
  o.extra = {{"seed", 11}, {"bench", "paper000.json"}};
  return o;
}

TrialsRun run_shard(int n, TrialShard shard, int jobs = 1) {
  MonteCarloOptions mc;
  mc.trials = n;
  mc.master_seed = 11;
  mc.show_progress = false;
  mc.jobs = jobs;
  mc.shard_index = shard.index;
  mc.shard_count = shard.count;
  TrialsRun run;
  run.options = align_options();
  run.n = n;
  run.shard = shard;
  run.trials = run_monte_carlo(seeded_trial, mc);
  return run;
}

class TrialShards : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("loupe_trial_shards_test_" + std::to_string(::getpid()));
    fs::remove_all(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

TEST_F(TrialShards, ShardTextIsOneBasedAndCheckedWithItsMeaning) {
  const TrialShard s = parse_trial_shard("2/4");
  EXPECT_EQ(s.index, 1);
  EXPECT_EQ(s.count, 4);
  EXPECT_EQ(to_string(s), "2/4");
  EXPECT_TRUE(parse_trial_shard("1/1").whole());
  for (const char* bad : {"0/4", "5/4", "2", "2/", "/4", "a/b", "-1/4", "2/4/8", "1/0", "1 /4"}) {
    try {
      parse_trial_shard(bad);
      ADD_FAILURE() << bad << " was taken";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("K/N"), std::string::npos) << e.what();
    }
  }
}

TEST_F(TrialShards, AShardRunsEveryNthTrialWithTheSeedsOfTheWholeRun) {
  const TrialsRun whole = run_shard(10, {0, 1});
  const TrialsRun second = run_shard(10, {1, 3}, 2);
  ASSERT_EQ(second.trials.size(), 3u);  // trials 1, 4, 7
  for (std::size_t k = 0; k < 3; ++k) {
    const TrialRecord& t = second.trials[k];
    EXPECT_EQ(t.index, 1 + 3 * static_cast<int>(k));
    EXPECT_EQ(t.seed, whole.trials[static_cast<std::size_t>(t.index)].seed);
    EXPECT_EQ(t.scalars.at("steps"), whole.trials[static_cast<std::size_t>(t.index)].scalars.at("steps"));
  }
  EXPECT_TRUE(run_shard(2, {2, 3}).trials.empty());  // more shards than trials: the last has none
  MonteCarloOptions bad;
  bad.shard_index = 3;
  bad.shard_count = 3;
  EXPECT_THROW(run_monte_carlo(seeded_trial, bad), Error);
}

TEST_F(TrialShards, ShardsWrittenReadAndMergedGiveTheUnshardedFilesExactly) {
  const int n = 11;
  write_trials_run(root_ / "whole", run_shard(n, {0, 1}));
  std::vector<TrialsRun> read;
  for (int k = 0; k < 3; ++k) {
    const fs::path dir = root_ / ("shard" + std::to_string(k));
    write_trials_run(dir, run_shard(n, {k, 3}, 2));
    const nlohmann::json summary = nlohmann::json::parse(read_all(dir / "summary.json"));
    EXPECT_EQ(summary["shard"], std::to_string(k + 1) + "/3");
    EXPECT_EQ(summary["run_trials"], n);
    read.push_back(read_trials_run(dir));
  }
  std::swap(read[0], read[2]);  // the order they are given in does not matter
  const TrialsRun merged = merge_trial_runs(read);
  ASSERT_EQ(merged.trials.size(), static_cast<std::size_t>(n));
  write_trials_run(root_ / "merged", merged);
  for (const char* file : {"summary.json", "report.html", "trials.json"}) {
    EXPECT_EQ(read_all(root_ / "merged" / file), read_all(root_ / "whole" / file)) << file;
  }
  const nlohmann::json summary = nlohmann::json::parse(read_all(root_ / "merged" / "summary.json"));
  EXPECT_FALSE(summary.contains("shard"));
  EXPECT_TRUE(summary["failures_by_stage"].contains("coarse orientation")) << summary["failures_by_stage"].dump();
  // A merged run merges again, as itself.
  EXPECT_EQ(merge_trial_runs({read_trials_run(root_ / "merged")}).trials.size(), static_cast<std::size_t>(n));
}

TEST_F(TrialShards, AMissingRepeatedOrForeignShardIsNamedAndNothingIsMerged) {
  const TrialsRun a = run_shard(6, {0, 2}), b = run_shard(6, {1, 2});
  auto message = [](const std::vector<TrialsRun>& shards) {
    try {
      merge_trial_runs(shards);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("merged");
  };
  EXPECT_NE(message({a}).find("missing shard 2/2"), std::string::npos) << message({a});
  EXPECT_NE(message({a, a, b}).find("shard 1/2 is given twice"), std::string::npos);
  TrialsRun other_seed = b;
  other_seed.options.extra["seed"] = 12;
  EXPECT_NE(message({a, other_seed}).find("differ in extra.seed"), std::string::npos) << message({a, other_seed});
  EXPECT_NE(message({a, run_shard(8, {1, 2})}).find("does not belong"), std::string::npos);
  TrialsRun cut = b;
  cut.trials.pop_back();  // a shard that stopped early
  EXPECT_NE(message({a, cut}).find("trial 5 (shard 2/2) is in none"), std::string::npos) << message({a, cut});
  EXPECT_NE(message({}).find("no shards"), std::string::npos);
}

TEST_F(TrialShards, ABadTrialsFileIsRefusedNamingTheFileAndKey) {
  write_trials_run(root_ / "s", run_shard(4, {1, 2}));
  auto message = [&](const std::string& text) {
    {
      std::ofstream(root_ / "s" / "trials.json") << text;
    }
    try {
      read_trials_run(root_ / "s");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("read");
  };
  const nlohmann::json good = nlohmann::json::parse(read_all(root_ / "s" / "trials.json"));
  nlohmann::json j = good;
  j["trials"][0]["index"] = 2;  // trial 2 belongs to shard 1/2
  EXPECT_NE(message(j.dump()).find("not one of shard 2/2"), std::string::npos) << message(j.dump());
  j = good;
  j["trials"][1] = j["trials"][0];
  EXPECT_NE(message(j.dump()).find("appears twice"), std::string::npos) << message(j.dump());
  j = good;
  j["format"] = "something else";
  EXPECT_NE(message(j.dump()).find("not a loupe trials file"), std::string::npos);
  j = good;
  j["shard"]["index"] = 3;
  EXPECT_NE(message(j.dump()).find("shard"), std::string::npos);
  EXPECT_NE(message("{").find("trials.json"), std::string::npos);
  EXPECT_EQ(message(good.dump()), "read");  // the good file reads
  try {
    read_trials_run(root_ / "nowhere");
    ADD_FAILURE() << "a folder without trials.json was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("holds trials.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace loupe::assembly
