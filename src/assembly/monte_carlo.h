#pragma once
// A generic Monte-Carlo runner (issue 6 §5): runs N trials of a function of (index, seed), with
// a progress bar, seeds derived reproducibly from one master seed, and a trial that throws
// recorded as failed with its reason instead of ending the run. What a trial does (randomise a
// bench, run a procedure, measure against the truth) is the caller's; trial_statistics.h
// summarises the records.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "assembly/trial_statistics.h"

namespace loupe::assembly {

// The seed of trial `index`: SplitMix64 of the master seed and the index. It depends on nothing
// else (not on N, nor on the order trials run in), so trial 17 of a run of 100 is trial 17 of a
// run of 1000, and one trial can be re-run alone from its seed.
std::uint64_t trial_seed(std::uint64_t master_seed, int index);

using TrialFunction = std::function<TrialRecord(int index, std::uint64_t seed)>;

struct MonteCarloOptions {
  int trials = 100;
  std::uint64_t master_seed = 1;
  std::string progress_label = "trials";
  bool show_progress = true;  // a core/progress.h bar on stderr
  // Called after each trial with its record (e.g. to log it or write it to a session), one call
  // at a time, in the order the trials end.
  std::function<void(const TrialRecord&)> on_trial;
  // Trials run on this many threads at once. With more than one the trial function must be safe
  // to call from several threads (each trial its own bench; an OpenGL context per thread).
  int jobs = 1;
  // Run only every shard_count-th trial from shard_index (0-based): trial i runs when
  // i % shard_count == shard_index, with the seed it has in the whole run, so that shards run on
  // other machines join into the whole run (assembly/trial_shards.h).
  int shard_index = 0;
  int shard_count = 1;
};

// Runs trials 0 .. trials-1, or the shard's among them (in order with one job; records in index
// order always: the result does not depend on jobs). Each record's index and seed are set by the
// runner (the function's values are overwritten). A trial that throws gives a failed record whose
// reason is "exception: <what>"; a failed record without a reason gets "failed (no reason given)".
// Throws loupe::Error for trials < 0, an empty function or a shard outside 0 <= index < count.
std::vector<TrialRecord> run_monte_carlo(const TrialFunction& trial, const MonteCarloOptions& options);

}  // namespace loupe::assembly
