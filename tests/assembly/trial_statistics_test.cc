// Trial statistics: the type-7 percentile against values NumPy gives, success rate, the exact
// summary.json keys issue 6 §5 asks for (align000 and peg002), targets, and the report files.
#include "assembly/trial_statistics.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::assembly {
namespace {
namespace fs = std::filesystem;

std::string read_all(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(TrialStatistics, PercentilesInterpolateBetweenOrderStatistics) {
  // numpy.percentile([15, 20, 35, 40, 50], [0, 25, 40, 50, 95, 100]) = 15, 20, 29, 35, 48, 50.
  const std::vector<double> v = {40, 15, 50, 35, 20};
  EXPECT_DOUBLE_EQ(percentile(v, 0), 15.0);
  EXPECT_DOUBLE_EQ(percentile(v, 25), 20.0);
  EXPECT_DOUBLE_EQ(percentile(v, 40), 29.0);
  EXPECT_DOUBLE_EQ(percentile(v, 50), 35.0);
  EXPECT_DOUBLE_EQ(percentile(v, 95), 48.0);
  EXPECT_DOUBLE_EQ(percentile(v, 100), 50.0);
  // 1..100: p95 = 95.05 (numpy).
  std::vector<double> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_NEAR(percentile(hundred, 95), 95.05, 1e-12);
  EXPECT_DOUBLE_EQ(percentile({7.0}, 95), 7.0);
  EXPECT_TRUE(std::isnan(percentile({}, 50)));
  EXPECT_DOUBLE_EQ(percentile({1.0, std::nan(""), 3.0}, 50), 2.0);  // NaN dropped
  EXPECT_THROW(percentile(v, 101), Error);
  EXPECT_THROW(percentile(v, -1), Error);
}

std::vector<TrialRecord> align_trials() {
  std::vector<TrialRecord> trials;
  for (int i = 0; i < 20; ++i) {
    TrialRecord t;
    t.index = i;
    t.seed = 1000 + i;
    t.success = i != 7;
    if (!t.success) t.failure_reason = "lost features of A";
    t.scalars["orientation_error_deg"] = 0.001 * (i + 1);  // 0.001 .. 0.020
    if (t.success) t.scalars["position_error_um"] = 0.02 * (i + 1);
    t.scalars["steps"] = 8 + i % 5;
    trials.push_back(t);
  }
  return trials;
}

TEST(TrialStatistics, TheAlign000SummaryHasTheIssuesKeys) {
  const auto trials = align_trials();
  TrialSummaryOptions options;
  options.procedure = "align000";
  options.fields = align000_summary_fields();
  options.min_success_rate = 1.0;
  options.extra = {{"master_seed", 5}};
  const nlohmann::json j = trial_summary_json(trials, options);
  EXPECT_EQ(j["n"], 20);
  EXPECT_DOUBLE_EQ(j["success_rate"].get<double>(), 0.95);
  for (const char* key : {"orientation_error_deg", "position_error_um"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_EQ(j[key].size(), 3u) << key;
    for (const char* stat : {"p50", "p95", "max"}) EXPECT_TRUE(j[key][stat].is_number()) << key << stat;
  }
  EXPECT_EQ(j["steps"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["steps"]["max"].get<double>(), 12.0);
  EXPECT_DOUBLE_EQ(j["steps"]["p50"].get<double>(), 10.0);
  // orientation 0.001..0.020: p50 = 0.0105, p95 = 0.001 + 0.95 * 19 * 0.001 = 0.01905.
  EXPECT_NEAR(j["orientation_error_deg"]["p50"].get<double>(), 0.0105, 1e-12);
  EXPECT_NEAR(j["orientation_error_deg"]["p95"].get<double>(), 0.01905, 1e-12);
  EXPECT_NEAR(j["orientation_error_deg"]["max"].get<double>(), 0.020, 1e-12);
  // Position over the 19 trials that report it (trial 7 failed without one).
  EXPECT_NEAR(j["position_error_um"]["max"].get<double>(), 0.40, 1e-12);
  EXPECT_TRUE(j["targets"]["orientation_error_deg"]["met"].get<bool>());
  EXPECT_TRUE(j["targets"]["position_error_um"]["met"].get<bool>());
  EXPECT_TRUE(j["targets"]["steps"]["met"].get<bool>());
  EXPECT_FALSE(j["targets"]["success_rate"]["met"].get<bool>());
  ASSERT_EQ(j["failures"].size(), 1u);
  EXPECT_EQ(j["failures"][0]["index"], 7);
  EXPECT_EQ(j["failures"][0]["reason"], "lost features of A");
  EXPECT_EQ(j["failure_reasons"]["lost features of A"], 1);
  EXPECT_EQ(j["trials"].size(), 20u);
  EXPECT_EQ(j["master_seed"], 5);
  EXPECT_EQ(j["procedure"], "align000");
}

TEST(TrialStatistics, ThePeg002SummaryHasTheIssuesKeys) {
  std::vector<TrialRecord> trials(4);
  const double reg[] = {0.2, 0.4, 0.3, 0.9};
  const double lat[] = {3.0, 5.0, 4.0, 12.0};
  for (int i = 0; i < 4; ++i) {
    trials[i].index = i;
    trials[i].success = i != 3;
    trials[i].failure_reason = i == 3 ? "no-go: predicted lateral error 12 um" : "";
    trials[i].scalars = {{"registration_error_px", reg[i]}, {"lateral_error_um", lat[i]}};
  }
  TrialSummaryOptions options;
  options.fields = peg002_summary_fields();
  options.include_trials = false;
  const nlohmann::json j = trial_summary_json(trials, options);
  EXPECT_EQ(j["n"], 4);
  EXPECT_DOUBLE_EQ(j["success_rate"].get<double>(), 0.75);
  EXPECT_EQ(j["registration_error_px"].size(), 2u);
  EXPECT_NEAR(j["registration_error_px"]["p50"].get<double>(), 0.35, 1e-12);
  EXPECT_NEAR(j["registration_error_px"]["p95"].get<double>(), 0.825, 1e-12);  // 0.4 + 0.85 * 0.5 at h = 2.85
  EXPECT_NEAR(j["lateral_error_um"]["p95"].get<double>(), 5.0 + 0.85 * 7.0, 1e-12);
  EXPECT_FALSE(j.contains("trials"));
  EXPECT_FALSE(j.contains("orientation_error_deg"));
}

TEST(TrialStatistics, FailuresCountByStageAndKindWithTheirNumbersLeftOut) {
  EXPECT_EQ(failure_kind("measure A: missing features: could not locate A in C3: 1 of 2 predicted lines of C3 agree on a "
                         "shift (need 2; L_3a4: 1 edges, nearest 17 px off)"),
            "measure A: missing features: could not locate A in C3: # of # predicted lines of C3 agree on a shift");
  EXPECT_EQ(failure_kind("coarse orientation did not converge below 0.03 deg within 25 cycles"),
            "coarse orientation did not converge below # deg within # cycles");
  EXPECT_EQ(failure_kind("CCD-3 moved -1.5e-3 mm, x=4, .5 px"), "CCD-3 moved # mm, x=#, # px");
  EXPECT_EQ(failure_kind("motion fault (insert along Y): contact: peg 'peg' touches 'rod': 17.4 um off (hole 50 um)"),
            "motion fault: contact: peg 'peg' touches 'rod': # um off");
  EXPECT_EQ(failure_kind("lost (of (nested) groups) A (cut short"), "lost A");
  EXPECT_EQ(failure_kind(""), "");
  std::vector<TrialRecord> trials(5);
  const char* stages[] = {"coarse orientation", "measure", "coarse orientation", "", "done"};
  const char* reasons[] = {"did not converge within 25 cycles", "lost A in C3", "did not converge within 30 cycles",
                           "", ""};
  for (int i = 0; i < 5; ++i) {
    trials[i].index = i;
    trials[i].success = i == 4;
    trials[i].stage = stages[i];
    trials[i].failure_reason = reasons[i];
  }
  const nlohmann::json j = trial_summary_json(trials, {});
  const nlohmann::json& by = j["failures_by_stage"];
  ASSERT_EQ(by.size(), 3u) << by.dump();
  EXPECT_EQ(by["coarse orientation"]["n"], 2);
  EXPECT_EQ(by["coarse orientation"]["kinds"]["did not converge within # cycles"], 2);
  EXPECT_EQ(by["measure"]["kinds"]["lost A in C3"], 1);
  EXPECT_EQ(by["(no stage given)"]["kinds"]["(no reason given)"], 1);
  EXPECT_FALSE(by.contains("done"));
}

TEST(TrialStatistics, ARecordReadsBackAsWrittenAndABadOneIsNamed) {
  TrialRecord t;
  t.index = 17;
  t.seed = 0xFEDCBA9876543210ull;  // all 64 bits
  t.success = false;
  t.failure_reason = "lost A";
  t.stage = "position alignment";
  t.scalars = {{"position_error_um", 1.0 / 3.0}, {"steps", 12}, {"missing", std::nan("")}};
  const nlohmann::json written = nlohmann::json::parse(to_json(t).dump());
  const TrialRecord back = trial_record_from_json(JsonNode(written, "trials.json", "trials[0]"));
  EXPECT_EQ(back.index, 17);
  EXPECT_EQ(back.seed, t.seed);
  EXPECT_FALSE(back.success);
  EXPECT_EQ(back.failure_reason, "lost A");
  EXPECT_EQ(back.stage, "position alignment");
  EXPECT_EQ(back.scalars.at("position_error_um"), 1.0 / 3.0);  // bit for bit through the text
  EXPECT_EQ(back.scalars.at("steps"), 12.0);
  EXPECT_TRUE(std::isnan(back.scalars.at("missing")));
  EXPECT_EQ(to_json(back), to_json(t));
  nlohmann::json bad = written;
  bad["seed"] = -3;
  try {
    trial_record_from_json(JsonNode(bad, "trials.json", "trials[0]"));
    FAIL() << "a negative seed was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("trials[0].seed"), std::string::npos) << e.what();
  }
  bad = written;
  bad.erase("scalars");
  EXPECT_THROW(trial_record_from_json(JsonNode(bad, "trials.json", "trials[0]")), Error);
}

TEST(TrialStatistics, StatisticNamesAreCheckedAndEmptyOnesAreNull) {
  const auto trials = align_trials();
  EXPECT_DOUBLE_EQ(trial_statistic(trials, "steps", "min"), 8.0);
  EXPECT_DOUBLE_EQ(trial_statistic(trials, "steps", "n"), 20.0);
  EXPECT_NEAR(trial_statistic(trials, "orientation_error_deg", "mean"), 0.0105, 1e-12);
  EXPECT_NEAR(trial_statistic(trials, "orientation_error_deg", "p99.5"), percentile({0.019, 0.020}, 90.5), 1e-12);
  EXPECT_THROW(trial_statistic(trials, "steps", "median"), Error);
  EXPECT_THROW(trial_statistic(trials, "steps", "p"), Error);
  EXPECT_THROW(trial_statistic(trials, "steps", "p150"), Error);
  TrialSummaryOptions options;
  SummaryField missing;
  missing.scalar = "no_such_scalar";
  missing.stats = {"p50", "n"};
  options.fields = {missing};
  const nlohmann::json j = trial_summary_json(trials, options);
  EXPECT_TRUE(j["no_such_scalar"]["p50"].is_null());
  EXPECT_EQ(j["no_such_scalar"]["n"], 0);
  EXPECT_DOUBLE_EQ(success_rate({}), 0.0);
}

TEST(TrialStatistics, WritesSummaryJsonAndASelfContainedReport) {
  const fs::path dir = fs::temp_directory_path() / ("loupe_trials_test_" + std::to_string(::getpid())) / "out";
  fs::remove_all(dir);
  TrialSummaryOptions options;
  options.title = "align000: 20 trials";
  options.procedure = "align000";
  options.fields = align000_summary_fields();
  options.min_success_rate = 1.0;
  write_trials_report(dir, align_trials(), options);
  const nlohmann::json j = nlohmann::json::parse(read_all(dir / "summary.json"));
  EXPECT_EQ(j["n"], 20);
  const std::string html = read_all(dir / "report.html");
  int svgs = 0;
  for (std::size_t p = html.find("<svg "); p != std::string::npos; p = html.find("<svg ", p + 1)) ++svgs;
  EXPECT_EQ(svgs, 3);  // one CDF per field
  EXPECT_NE(html.find("CDF of orientation error (deg)"), std::string::npos);
  EXPECT_NE(html.find("<tr class=\"bad\"><td>success rate</td>"), std::string::npos);
  EXPECT_NE(html.find("<tr class=\"ok\"><td>orientation error (deg)</td><td>20</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>lost features of A</td>"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  if (std::getenv("LOUPE_KEEP_TEST_OUTPUT")) {
    std::cout << "trials report: " << (dir / "report.html").string() << "\n";
  } else {
    fs::remove_all(dir.parent_path());
  }
}

}  // namespace
}  // namespace loupe::assembly
