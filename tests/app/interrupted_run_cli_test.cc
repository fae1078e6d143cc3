// A run stopped the hard way, as a user meets it: `loupe run` killed with SIGKILL mid-session, and
// one that meets a full disk (a file-size limit). Neither loses what was written: the session reads
// up to its last whole record and `loupe report` makes a report from it that says where it ends.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "app/run_loupe.h"
#include "assembly/session_replay.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("loupe_interrupted_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

std::size_t lines_in(const fs::path& file) {
  std::ifstream in(file);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

nlohmann::json summary_of(const fs::path& dir) {
  std::ifstream in(dir / "summary.json");
  return nlohmann::json::parse(in);
}

TEST(InterruptedRun, KilledMidSessionTheSessionReadsToItsLastRecordAndReports) {
  const fs::path out = scratch("kill");
  const fs::path log = out / "peg002_session" / "log.jsonl";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execl(LOUPE_EXE, LOUPE_EXE, "run", "--procedure", "peg002", "--out", out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // A whole run logs about 75 records; kill it a quarter of the way, while it works.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (lines_in(log) < 20 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed";
  ASSERT_GE(lines_in(log), 20u);

  const assembly::SessionLog session = assembly::read_session(out / "peg002_session");
  EXPECT_FALSE(session.ended_cleanly);
  EXPECT_GE(session.records.size(), 20u);
  const auto r = testing::run_loupe("report --session '" + (out / "peg002_session").string() + "' --out '" +
                                    (out / "report").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("cut short"));
  const nlohmann::json s = summary_of(out / "report");
  EXPECT_FALSE(s["success"].get<bool>());
  ASSERT_EQ(s["procedures"].size(), 1u);
  EXPECT_EQ(s["procedures"][0]["procedure"], "peg002");
  EXPECT_THAT(s["procedures"][0]["reason"].get<std::string>(), HasSubstr("cut short"));
  EXPECT_TRUE(fs::exists(out / "report" / "report.html"));
  fs::remove_all(out);
}

TEST(InterruptedRun, AFullDiskFailsTheRunWithTheReasonAndTheSessionStillReports) {
  const fs::path out = scratch("full");
  // At most 1 MB a file (sh counts 512-byte blocks): the session's manifest, bench copy and log
  // fit; its first frame (CCD-1, about 1.3 MB as PNG) does not.
  const auto r = testing::run_loupe("run --procedure peg002 --out '" + out.string() + "'", "ulimit -f 2000;");
  ASSERT_EQ(r.exit_code, 1) << r.output;  // a failed procedure, not a death by SIGXFSZ
  EXPECT_THAT(r.output, HasSubstr("peg002: FAILED"));
  EXPECT_THAT(r.output, HasSubstr("00000_CCD-1.png: cannot write image (disk full"));
  // No half-written file is left where a whole one was expected.
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
  const assembly::SessionLog session = assembly::read_session(out / "peg002_session");
  EXPECT_GE(session.records.size(), 3u);
  const auto report = testing::run_loupe("report --session '" + (out / "peg002_session").string() + "'");
  ASSERT_EQ(report.exit_code, 0) << report.output;
  EXPECT_FALSE(summary_of(out / "peg002_session" / "report")["success"].get<bool>());
  fs::remove_all(out);
}

}  // namespace
}  // namespace loupe
