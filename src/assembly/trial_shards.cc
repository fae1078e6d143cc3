#include "assembly/trial_shards.h"

#include <algorithm>
#include <cctype>
#include <set>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/printable_text.h"

namespace loupe::assembly {
namespace {

constexpr int kVersion = 1;

int parse_positive(const std::string& digits) {
  if (digits.empty() || digits.size() > 6 ||
      !std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); })) {
    return -1;
  }
  return std::stoi(digits);
}

// The first key of two summary options that differ ("extra.seed", "fields", ...).
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b) {
  std::set<std::string> keys;
  for (auto it = a.begin(); it != a.end(); ++it) keys.insert(it.key());
  for (auto it = b.begin(); it != b.end(); ++it) keys.insert(it.key());
  for (const auto& k : keys) {
    const bool in_a = a.contains(k), in_b = b.contains(k);
    if (in_a && in_b && a[k] == b[k]) continue;
    if (in_a && in_b && a[k].is_object() && b[k].is_object()) return k + "." + first_difference(a[k], b[k]);
    return k;
  }
  return "";
}

}  // namespace

TrialShard parse_trial_shard(const std::string& text) {
  const auto slash = text.find('/');
  const int k = slash == std::string::npos ? -1 : parse_positive(text.substr(0, slash));
  const int n = slash == std::string::npos ? -1 : parse_positive(text.substr(slash + 1));
  if (k < 1 || n < 1 || k > n) {
    throw Error("--shard \"" + printable_text(text) + "\": expected K/N with 1 <= K <= N (e.g. 2/4: every 4th trial from the 2nd)");
  }
  return {k - 1, n};
}

std::string to_string(const TrialShard& shard) {
  return std::to_string(shard.index + 1) + "/" + std::to_string(shard.count);
}

nlohmann::json to_json(const TrialSummaryOptions& o) {
  nlohmann::json fields = nlohmann::json::array();
  for (const auto& f : o.fields) {
    fields.push_back({{"scalar", f.scalar},
                      {"stats", f.stats},
                      {"label", f.label},
                      {"target", f.target ? nlohmann::json(*f.target) : nlohmann::json(nullptr)},
                      {"target_stat", f.target_stat}});
  }
  return {{"title", o.title},
          {"procedure", o.procedure},
          {"fields", fields},
          {"min_success_rate", o.min_success_rate ? nlohmann::json(*o.min_success_rate) : nlohmann::json(nullptr)},
          {"extra", o.extra.is_null() ? nlohmann::json::object() : o.extra},
          {"include_trials", o.include_trials}};
}

TrialSummaryOptions trial_summary_options_from_json(const JsonNode& j) {
  TrialSummaryOptions o;
  o.title = j.at("title").as_string();
  o.procedure = j.at("procedure").as_string();
  for (const JsonNode& f : j.at("fields").items()) {
    SummaryField field;
    field.scalar = f.at("scalar").as_string();
    if (field.scalar.empty()) f.at("scalar").fail("a summary field needs a scalar name");
    field.stats.clear();
    for (const JsonNode& s : f.at("stats").items()) field.stats.push_back(s.as_string());
    field.label = f.at("label").as_string();
    if (!f.at("target").raw().is_null()) field.target = f.at("target").as_double();
    field.target_stat = f.at("target_stat").as_string();
    o.fields.push_back(std::move(field));
  }
  if (!j.at("min_success_rate").raw().is_null()) o.min_success_rate = j.at("min_success_rate").as_double();
  const JsonNode extra = j.at("extra");
  if (!extra.raw().is_object()) extra.fail("expected an object (the summary's extra keys)");
  o.extra = extra.raw();
  o.include_trials = j.at("include_trials").as_bool();
  return o;
}

void write_trials_run(const std::filesystem::path& dir, const TrialsRun& run) {
  TrialSummaryOptions options = run.options;
  if (!run.shard.whole()) {
    if (options.extra.is_null()) options.extra = nlohmann::json::object();
    options.extra["shard"] = to_string(run.shard);
    options.extra["run_trials"] = run.n;
    options.title += " (shard " + to_string(run.shard) + " of a run of " + std::to_string(run.n) + " trials)";
  }
  write_trials_report(dir, run.trials, options);
  nlohmann::json trials = nlohmann::json::array();
  for (const auto& t : run.trials) trials.push_back(to_json(t));
  const nlohmann::json j = {{"format", "loupe trials"},
                            {"version", kVersion},
                            {"n", run.n},
                            {"shard", {{"index", run.shard.index + 1}, {"count", run.shard.count}}},
                            {"summary_options", to_json(run.options)},
                            {"trials", trials}};
  write_file_atomically(dir / "trials.json", j.dump(1) + "\n");
}

TrialsRun read_trials_run(const std::filesystem::path& dir_or_file) {
  const std::filesystem::path file =
      std::filesystem::is_directory(dir_or_file) ? dir_or_file / "trials.json" : dir_or_file;
  if (!std::filesystem::exists(file)) {
    throw Error(file.string() + ": no such file (a folder written by `loupe trials` holds trials.json)");
  }
  const JsonDocument doc(file);
  const JsonNode root = doc.root();
  if (root.get_string("format", "") != "loupe trials") root.fail("not a loupe trials file (format \"loupe trials\")");
  if (root.at("version").as_int() != kVersion) {
    root.at("version").fail("version " + std::to_string(root.at("version").as_int()) + " is not one this loupe reads (" +
                            std::to_string(kVersion) + ")");
  }
  TrialsRun run;
  run.n = root.at("n").as_int();
  if (run.n < 0) root.at("n").fail("must be >= 0");
  const JsonNode shard = root.at("shard");
  const int k = shard.at("index").as_int();
  run.shard.count = shard.at("count").as_int();
  if (run.shard.count < 1 || k < 1 || k > run.shard.count) shard.fail("expected 1 <= index <= count");
  run.shard.index = k - 1;
  run.options = trial_summary_options_from_json(root.at("summary_options"));
  std::set<int> seen;
  for (const JsonNode& t : root.at("trials").items()) {
    TrialRecord r = trial_record_from_json(t);
    if (r.index >= run.n || r.index % run.shard.count != run.shard.index) {
      t.at("index").fail("trial " + std::to_string(r.index) + " is not one of shard " + to_string(run.shard) +
                         " of a run of " + std::to_string(run.n));
    }
    if (!seen.insert(r.index).second) t.at("index").fail("trial " + std::to_string(r.index) + " appears twice");
    run.trials.push_back(std::move(r));
  }
  std::sort(run.trials.begin(), run.trials.end(), [](const TrialRecord& a, const TrialRecord& b) { return a.index < b.index; });
  return run;
}

TrialsRun merge_trial_runs(const std::vector<TrialsRun>& shards) {
  if (shards.empty()) throw Error("trials merge: no shards to merge");
  const TrialsRun& first = shards.front();
  const nlohmann::json options = to_json(first.options);
  std::vector<int> found(static_cast<std::size_t>(first.shard.count), 0);
  for (const auto& s : shards) {
    if (s.shard.count != first.shard.count || s.n != first.n) {
      throw Error("trials merge: shard " + to_string(s.shard) + " of a run of " + std::to_string(s.n) +
                  " trials does not belong with shard " + to_string(first.shard) + " of a run of " +
                  std::to_string(first.n));
    }
    const nlohmann::json these = to_json(s.options);
    if (these != options) {
      throw Error("trials merge: shards " + to_string(first.shard) + " and " + to_string(s.shard) +
                  " come from runs that differ in " + first_difference(options, these));
    }
    if (++found[static_cast<std::size_t>(s.shard.index)] > 1) {
      throw Error("trials merge: shard " + to_string(s.shard) + " is given twice");
    }
  }
  std::string missing;
  for (int k = 0; k < first.shard.count; ++k) {
    if (!found[static_cast<std::size_t>(k)]) missing += (missing.empty() ? "" : ", ") + to_string({k, first.shard.count});
  }
  if (!missing.empty()) throw Error("trials merge: missing shard " + missing);
  TrialsRun whole;
  whole.options = first.options;
  whole.n = first.n;
  for (const auto& s : shards) whole.trials.insert(whole.trials.end(), s.trials.begin(), s.trials.end());
  std::sort(whole.trials.begin(), whole.trials.end(),
            [](const TrialRecord& a, const TrialRecord& b) { return a.index < b.index; });
  // A shard that stopped early would leave trials out: say which, rather than summarise fewer.
  for (int i = 0, k = 0; i < whole.n; ++i) {
    if (k < static_cast<int>(whole.trials.size()) && whole.trials[static_cast<std::size_t>(k)].index == i) {
      ++k;
      continue;
    }
    throw Error("trials merge: trial " + std::to_string(i) + " (shard " + to_string({i % first.shard.count, first.shard.count}) +
                ") is in none of the shards");
  }
  return whole;
}

}  // namespace loupe::assembly
