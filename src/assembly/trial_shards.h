#pragma once
// Trials run in shards and joined (issue 15 §1): `loupe trials --shard K/N` runs every N-th trial
// from the K-th (each with the seed it has in the whole run), on any machine, and `loupe trials
// merge DIR...` joins the shards' folders into the summary and report one run of all the trials
// would have written. A lab's batch scheduler (Slurm job arrays, GNU parallel) runs the shards.
//
// Besides summary.json and report.html, every trials folder holds trials.json: what the merge
// needs, and nothing a reader of the summary would look for there:
//   {"format": "loupe trials", "version": 1, "n": <trials in the whole run>,
//    "shard": {"index": K (1-based), "count": N}, "summary_options": {...}, "trials": [records]}
// summary_options is the summary's title, procedure, fields (with their targets), success-rate
// target and extra keys, so that the merged summary is made exactly as the unsharded one.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "assembly/trial_statistics.h"

namespace loupe::assembly {

struct TrialShard {
  int index = 0;  // 0-based here; "K/N" in text is 1-based (K = index + 1)
  int count = 1;
  bool whole() const { return count == 1; }
};

// "K/N" with 1 <= K <= N (as `--shard 2/4`); throws loupe::Error quoting the text.
TrialShard parse_trial_shard(const std::string& text);
std::string to_string(const TrialShard& shard);  // "K/N"

nlohmann::json to_json(const TrialSummaryOptions& options);
TrialSummaryOptions trial_summary_options_from_json(const JsonNode& j);

// What one trials folder holds for the merge.
struct TrialsRun {
  TrialSummaryOptions options;  // without the shard's note
  int n = 0;                    // trials in the whole run
  TrialShard shard;
  std::vector<TrialRecord> trials;  // the shard's, in index order
};

// Writes DIR/summary.json and DIR/report.html (write_trials_report; a shard's summary also says
// which shard it is, under "shard", and how many trials the whole run has, under "run_trials") and
// DIR/trials.json, all atomically.
void write_trials_run(const std::filesystem::path& dir, const TrialsRun& run);

// Reads DIR/trials.json (or the file itself when given one). Throws loupe::Error naming the file and
// what is wrong.
TrialsRun read_trials_run(const std::filesystem::path& dir_or_file);

// Joins the shards of one run into the whole run: every shard of the same count exactly once, with
// the same n and summary options, and each trial where its shard puts it. Throws loupe::Error
// naming the missing or repeated shard, or the first option that differs. A whole run (1/1) merges
// with nothing else, as itself.
TrialsRun merge_trial_runs(const std::vector<TrialsRun>& shards);

}  // namespace loupe::assembly
