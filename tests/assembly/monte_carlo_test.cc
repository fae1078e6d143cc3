// The Monte-Carlo runner: reproducible seeds independent of N, every trial run in order, a trial
// that throws recorded as failed with its reason while the others go on.
#include "assembly/monte_carlo.h"

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <set>
#include <thread>

#include <random>
#include <set>
#include <stdexcept>

#include "core/error.h"

namespace loupe::assembly {
namespace {

TEST(MonteCarlo, SeedsAreReproducibleDistinctAndIndependentOfN) {
  std::set<std::uint64_t> seen;
  for (int i = 0; i < 1000; ++i) {
    EXPECT_EQ(trial_seed(42, i), trial_seed(42, i));
    seen.insert(trial_seed(42, i));
  }
  EXPECT_EQ(seen.size(), 1000u);
  EXPECT_NE(trial_seed(42, 0), trial_seed(43, 0));
  EXPECT_NE(trial_seed(0, 0), 0u);
  MonteCarloOptions few, many;
  few.trials = 5;
  many.trials = 50;
  few.master_seed = many.master_seed = 9;
  few.show_progress = many.show_progress = false;
  auto trial = [](int, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    TrialRecord r;
    r.success = true;
    r.scalars["value"] = std::uniform_real_distribution<double>(0, 1)(rng);
    return r;
  };
  const auto a = run_monte_carlo(trial, few);
  const auto b = run_monte_carlo(trial, many);
  ASSERT_EQ(a.size(), 5u);
  ASSERT_EQ(b.size(), 50u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(a[i].index, i);
    EXPECT_EQ(a[i].seed, b[i].seed);
    EXPECT_EQ(a[i].scalars.at("value"), b[i].scalars.at("value"));
  }
}

TEST(MonteCarlo, AThrowingTrialFailsWithItsReasonAndTheRestGoOn) {
  MonteCarloOptions options;
  options.trials = 10;
  options.master_seed = 3;
  options.show_progress = true;  // exercises the bar (on stderr)
  std::vector<int> seen;
  options.on_trial = [&](const TrialRecord& r) { seen.push_back(r.index); };
  const auto records = run_monte_carlo(
      [](int index, std::uint64_t) {
        if (index == 3) throw Error("stage stalled: axis rx");
        if (index == 5) throw 17;
        TrialRecord r;
        r.index = 99;  // overwritten by the runner
        r.success = index != 8;
        r.scalars["steps"] = index;
        return r;
      },
      options);
  ASSERT_EQ(records.size(), 10u);
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_FALSE(records[3].success);
  EXPECT_EQ(records[3].failure_reason, "exception: stage stalled: axis rx");
  EXPECT_EQ(records[3].seed, trial_seed(3, 3));
  EXPECT_EQ(records[5].failure_reason, "exception: (not a std::exception)");
  EXPECT_EQ(records[8].failure_reason, "failed (no reason given)");
  EXPECT_TRUE(records[9].success);
  EXPECT_EQ(records[9].index, 9);
  EXPECT_EQ(records[9].scalars.at("steps"), 9.0);
  EXPECT_DOUBLE_EQ(success_rate(records), 0.7);
}

// Three jobs: every trial runs once, on several threads, and the records come back in index
// order with the same seeds and values as one job gives.
TEST(MonteCarlo, JobsRunTheSameTrialsOnSeveralThreads) {
  MonteCarloOptions options;
  options.trials = 30;
  options.master_seed = 5;
  options.show_progress = false;
  std::mutex m;
  std::set<std::thread::id> threads;
  int calls = 0;
  auto trial = [&](int index, std::uint64_t seed) {
    {
      const std::lock_guard<std::mutex> lock(m);
      threads.insert(std::this_thread::get_id());
      ++calls;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    TrialRecord r;
    r.success = index % 7 != 0;
    r.scalars["value"] = static_cast<double>(seed % 1000);
    return r;
  };
  const auto one = run_monte_carlo(trial, options);
  options.jobs = 3;
  threads.clear();
  const auto three = run_monte_carlo(trial, options);
  EXPECT_EQ(calls, 60);
  EXPECT_GT(threads.size(), 1u);
  ASSERT_EQ(three.size(), one.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(three[i].index, static_cast<int>(i));
    EXPECT_EQ(three[i].seed, one[i].seed);
    EXPECT_EQ(three[i].success, one[i].success);
    EXPECT_EQ(three[i].scalars.at("value"), one[i].scalars.at("value"));
  }
  options.jobs = 0;
  EXPECT_THROW(run_monte_carlo(trial, options), Error);
}

TEST(MonteCarlo, RefusesBadOptions) {
  MonteCarloOptions options;
  options.trials = -1;
  options.show_progress = false;
  EXPECT_THROW(run_monte_carlo([](int, std::uint64_t) { return TrialRecord{}; }, options), Error);
  options.trials = 1;
  EXPECT_THROW(run_monte_carlo(TrialFunction{}, options), Error);
  options.trials = 0;
  EXPECT_TRUE(run_monte_carlo([](int, std::uint64_t) { return TrialRecord{}; }, options).empty());
}

}  // namespace
}  // namespace loupe::assembly
