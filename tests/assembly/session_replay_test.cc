// Reading a session back: records in order, a last line cut by a crash dropped and flagged, a
// damaged line named by file and line, and the replay feeding records by kind and by bench time.
#include "assembly/session_replay.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "assembly/test_folders.h"
#include "core/error.h"

namespace loupe::assembly {
namespace {
namespace fs = std::filesystem;

using testing::fresh_dir;
using testing::test_root;
using testing::read_all;


void write_all(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
}

// A small recorded run: commands and estimates over bench time 0..0.9 s, with a frame.
void record_run(const fs::path& dir) {
  Session session(dir);
  double t = 0.0;
  session.set_bench_clock([&] { return t; });
  for (int step = 1; step <= 5; ++step) {
    t = 0.2 * step - 0.1;
    const RecordContext ctx{"align000", step <= 3 ? "coarse orientation" : "position", step};
    session.log(record_kind::kCommand, {{"axis", "rx"}, {"delta_deg", 0.1 * step}}, ctx);
    session.log(record_kind::kEstimate, {{"errors", {{"dx_um", 10.0 / step}}}}, ctx,
                nlohmann::json{{"errors", {{"dx_um", 10.0 / step + 0.1}}}});
  }
  session.save_frame("C2", cv::Mat(8, 8, CV_8UC1, cv::Scalar(77)), {"align000", "position", 5});
}

TEST(SessionReplay, ReadsTheRecordsBackInOrderWithTheirTruth) {
  const fs::path dir = fresh_dir("order");
  record_run(dir);
  const SessionLog log = read_session(dir);
  EXPECT_TRUE(log.ended_cleanly);
  EXPECT_FALSE(log.truncated_last_line);
  ASSERT_EQ(log.records.size(), 1u + 10u + 1u + 1u);
  for (std::size_t i = 0; i < log.records.size(); ++i) EXPECT_EQ(log.records[i].seq, i);
  const auto estimates = log.of_kind("estimate", "align000");
  ASSERT_EQ(estimates.size(), 5u);
  EXPECT_DOUBLE_EQ(estimates[1]->payload["errors"]["dx_um"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ((*estimates[1]->truth)["errors"]["dx_um"].get<double>(), 5.1);
  EXPECT_EQ(estimates[3]->context.stage, "position");
  EXPECT_EQ(estimates[3]->context.step, 4);
  ASSERT_TRUE(estimates[3]->bench_time_s.has_value());
  EXPECT_NEAR(*estimates[3]->bench_time_s, 0.7, 1e-12);
  EXPECT_TRUE(log.of_kind("estimate", "peg002").empty());
}

TEST(SessionReplay, FeedsRecordsByKindAndByBenchTime) {
  const fs::path dir = fresh_dir("feed");
  record_run(dir);
  SessionReplay replay(read_session(dir));
  replay.set_kinds({"command"});
  std::vector<int> steps;
  const int fed = replay.advance_to_bench_time(0.5, [&](const SessionRecord& r) { steps.push_back(r.context.step); });
  EXPECT_EQ(fed, 2);  // commands at 0.1 and 0.3 s
  EXPECT_EQ(steps, (std::vector<int>{1, 2}));
  ASSERT_NE(replay.peek(), nullptr);
  EXPECT_EQ(replay.peek()->context.step, 3);
  EXPECT_EQ(replay.feed_all([&](const SessionRecord& r) { steps.push_back(r.context.step); }), 3);
  EXPECT_EQ(steps, (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_TRUE(replay.done());
  EXPECT_EQ(replay.next(), nullptr);
  replay.rewind();
  replay.set_kinds({});
  std::vector<std::string> kinds;
  replay.feed_all([&](const SessionRecord& r) { kinds.push_back(r.kind); });
  ASSERT_EQ(kinds.size(), 13u);
  EXPECT_EQ(kinds.front(), "session_start");
  EXPECT_EQ(kinds[kinds.size() - 2], "frame");
  EXPECT_EQ(kinds.back(), "session_end");
}

TEST(SessionReplay, ToleratesALastLineCutByACrashAtAnyByte) {
  const fs::path dir = fresh_dir("truncated");
  record_run(dir);
  const fs::path log_file = dir / "log.jsonl";
  const std::string full = read_all(log_file);
  const SessionLog whole = read_session(dir);
  // Cut the file at every byte of its last two lines: every complete line before the cut is kept.
  const std::size_t last_two = full.rfind('\n', full.rfind('\n', full.size() - 2) - 1) + 1;
  for (std::size_t cut = last_two; cut < full.size(); ++cut) {
    write_all(log_file, full.substr(0, cut));
    const SessionLog log = read_session(dir);
    const std::size_t complete_lines = static_cast<std::size_t>(std::count(full.begin(), full.begin() + cut, '\n'));
    const bool at_line_end = full[cut - 1] == '\n';
    const bool only_newline_missing = full[cut] == '\n';
    ASSERT_EQ(log.records.size(), complete_lines + (only_newline_missing ? 1 : 0)) << "cut at " << cut;
    EXPECT_EQ(log.truncated_last_line, !at_line_end && !only_newline_missing) << "cut at " << cut;
    // Only the final newline lost: the session_end record is whole.
    EXPECT_EQ(log.ended_cleanly, cut == full.size() - 1) << "cut at " << cut;
    for (std::size_t i = 0; i < log.records.size(); ++i) EXPECT_EQ(log.records[i].kind, whole.records[i].kind);
  }
}

TEST(SessionReplay, NamesTheFileAndLineOfADamagedRecord) {
  const fs::path dir = fresh_dir("damaged");
  record_run(dir);
  const fs::path log_file = dir / "log.jsonl";
  std::string text = read_all(log_file);
  // Line 4: damage in the middle of the file (a terminated line) is an error, not a crash.
  std::size_t begin = 0;
  for (int i = 0; i < 3; ++i) begin = text.find('\n', begin) + 1;
  const std::string good = text;
  text.replace(begin, 10, "{\"seq\":oops");
  write_all(log_file, text);
  try {
    read_session(dir);
    FAIL() << "a damaged line was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("log.jsonl:4"), std::string::npos) << e.what();
  }
  // A record missing a key is named by line and key.
  std::string missing = good;
  const std::size_t kind_at = missing.find("\"kind\"", begin);
  missing.replace(kind_at, 6, "\"kynd\"");
  write_all(log_file, missing);
  try {
    read_session(dir);
    FAIL() << "a record without kind was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("log.jsonl:4: kind: missing required key"), std::string::npos) << e.what();
  }
  // A lost line shows as a gap in seq.
  std::string gap = good;
  const std::size_t line4_end = gap.find('\n', begin) + 1;
  gap.erase(begin, line4_end - begin);
  write_all(log_file, gap);
  try {
    read_session(dir);
    FAIL() << "a gap in seq was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("log.jsonl:4: seq 4 where 3 was expected"), std::string::npos) << e.what();
  }
  SessionReadOptions lenient;
  lenient.check_sequence = false;
  EXPECT_EQ(read_session(dir, lenient).records.size(), 12u);
}

TEST(SessionReplay, RefusesAFolderThatIsNotASession) {
  const fs::path dir = fresh_dir("not_a_session");
  fs::create_directories(dir);
  EXPECT_THROW(read_session(dir), Error);
  write_all(dir / "session.json", "{\"format\": \"something else\", \"version\": 1}");
  try {
    read_session(dir);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("session.json: format"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace loupe::assembly
