#include "assembly/monte_carlo.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <memory>

#include "core/error.h"
#include "core/log.h"
#include "core/progress.h"

namespace loupe::assembly {

namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

std::uint64_t trial_seed(std::uint64_t master_seed, int index) {
  // Two rounds: the master seed is mixed first, so nearby master seeds give unrelated sequences.
  return splitmix64(splitmix64(master_seed) ^ (static_cast<std::uint64_t>(index) * 0xD1B54A32D192ED03ull));
}

namespace {

TrialRecord run_one(const TrialFunction& trial, int i, std::uint64_t seed) {
  TrialRecord record;
  try {
    record = trial(i, seed);
    if (!record.success && record.failure_reason.empty()) record.failure_reason = "failed (no reason given)";
  } catch (const std::exception& e) {
    record = TrialRecord{};
    record.success = false;
    record.failure_reason = std::string("exception: ") + e.what();
  } catch (...) {
    record = TrialRecord{};
    record.success = false;
    record.failure_reason = "exception: (not a std::exception)";
  }
  record.index = i;
  record.seed = seed;
  return record;
}

}  // namespace

std::vector<TrialRecord> run_monte_carlo(const TrialFunction& trial, const MonteCarloOptions& options) {
  if (options.trials < 0) throw Error("monte carlo: trials = " + std::to_string(options.trials) + " (must be >= 0)");
  if (!trial) throw Error("monte carlo: no trial function");
  if (options.jobs < 1) throw Error("monte carlo: jobs = " + std::to_string(options.jobs) + " (must be >= 1)");
  if (options.shard_count < 1 || options.shard_index < 0 || options.shard_index >= options.shard_count) {
    throw Error("monte carlo: shard " + std::to_string(options.shard_index) + " of " +
                std::to_string(options.shard_count) + " (must be 0 <= shard < count)");
  }
  std::vector<int> indices;
  for (int i = options.shard_index; i < options.trials; i += options.shard_count) indices.push_back(i);
  const int n = static_cast<int>(indices.size());
  std::unique_ptr<ProgressBar> bar;
  if (options.show_progress) bar = std::make_unique<ProgressBar>(options.progress_label, n);
  std::vector<TrialRecord> records(indices.size());
  std::mutex done_mutex;  // the bar, on_trial and the failure count
  int failures = 0;
  std::atomic<int> next{0};
  auto work = [&] {
    for (int k = next++; k < n; k = next++) {
      const int i = indices[static_cast<std::size_t>(k)];
      TrialRecord record = run_one(trial, i, trial_seed(options.master_seed, i));
      const std::lock_guard<std::mutex> lock(done_mutex);
      if (!record.success) {
        ++failures;
        LOUPE_LOG(kDebug, "trial " << i << " (seed " << record.seed << ") failed: " << record.failure_reason);
      }
      if (options.on_trial) options.on_trial(record);
      records[static_cast<std::size_t>(k)] = std::move(record);
      if (bar) bar->advance(1, failures > 0 ? std::to_string(failures) + " failed" : "");
    }
  };
  const int workers = std::min(options.jobs, std::max(n, 1));
  if (workers == 1) {
    work();
  } else {
    std::vector<std::thread> threads;
    for (int w = 0; w < workers; ++w) threads.emplace_back(work);
    for (auto& t : threads) t.join();
  }
  if (bar) bar->finish();
  return records;
}

}  // namespace loupe::assembly
