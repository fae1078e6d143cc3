// Session folders: creation and refusal to overwrite, copies of the bench and calibration files,
// the JSONL log (one record per line, flushed as it goes), frames with their truth, the procedure
// adapter, and a crash: a child process killed while it logs loses nothing it was told was written.
#include "assembly/session.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "assembly/procedure.h"
#include "assembly/session_replay.h"
#include "assembly/test_folders.h"
#include "core/error.h"

namespace loupe::assembly {
namespace {
namespace fs = std::filesystem;

using testing::source_dir;

using testing::fresh_dir;
using testing::read_all;
using testing::test_root;

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}


TEST(Session, WritesOneJsonObjectPerLineAsItGoes) {
  const fs::path dir = fresh_dir("lines");
  Session session(dir);
  double t = 1.5;
  session.set_bench_clock([&] { return t; });
  session.log(record_kind::kCommand, {{"axis", "cx"}, {"target_mm", 0.25}}, {"align000", "coarse orientation", 3});
  EXPECT_EQ(session.records_written(), 2u);
  t = 2.0;
  session.log(record_kind::kEstimate, {{"errors", {{"dtheta_x_deg", 0.04}}}}, {"align000", "coarse orientation", 3},
              nlohmann::json{{"errors", {{"dtheta_x_deg", 0.041}}}});
  // Flushed as it goes: both lines are in the file before the session is closed.
  const auto lines = lines_of(session.log_file());
  ASSERT_EQ(lines.size(), 3u);  // session_start, command, estimate
  const auto start = nlohmann::json::parse(lines[0]);
  EXPECT_EQ(start["kind"], "session_start");
  EXPECT_TRUE(start["bench_time_s"].is_null());  // written before the clock was set
  const auto command = nlohmann::json::parse(lines[1]);
  EXPECT_EQ(command["seq"], 1);
  EXPECT_EQ(command["kind"], "command");
  EXPECT_EQ(command["procedure"], "align000");
  EXPECT_EQ(command["stage"], "coarse orientation");
  EXPECT_EQ(command["step"], 3);
  EXPECT_EQ(command["payload"]["axis"], "cx");
  EXPECT_DOUBLE_EQ(command["bench_time_s"].get<double>(), 1.5);
  EXPECT_FALSE(command.contains("truth"));
  EXPECT_GT(command["wall_time_s"].get<double>(), 1.7e9);  // seconds since 1970, after 2023
  const auto estimate = nlohmann::json::parse(lines[2]);
  EXPECT_DOUBLE_EQ(estimate["bench_time_s"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(estimate["truth"]["errors"]["dtheta_x_deg"].get<double>(), 0.041);
  session.close();
  const auto closed = lines_of(session.log_file());
  ASSERT_EQ(closed.size(), 4u);
  EXPECT_EQ(nlohmann::json::parse(closed[3])["kind"], "session_end");
  EXPECT_THROW(session.log("note", {}), Error);
}

TEST(Session, RefusesANonEmptyFolderUnlessToldAndThenKeepsForeignFiles) {
  const fs::path dir = fresh_dir("refuse");
  { Session first(dir); first.log("note", {{"text", "first"}}); }
  try {
    Session second(dir);
    FAIL() << "a non-empty folder was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not empty"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "operator_notes.txt") << "keep me";
  {
    SessionOptions options;
    options.overwrite = true;
    Session third(dir, options);
  }
  EXPECT_TRUE(fs::exists(dir / "operator_notes.txt"));
  const SessionLog log = read_session(dir);
  ASSERT_EQ(log.records.size(), 2u);  // the new session only: start and end
  EXPECT_TRUE(log.ended_cleanly);
  EXPECT_THROW(Session(dir / "operator_notes.txt"), Error);  // a file, not a folder
}

TEST(Session, CopiesTheBenchAndCalibrationFiles) {
  const fs::path dir = fresh_dir("copies");
  const fs::path bench = source_dir() / "assets" / "benches" / "paper000.json";
  ASSERT_TRUE(fs::exists(bench)) << "LOUPE_SOURCE_DIR not set?";
  const fs::path calib_dir = fresh_dir("calib_src");
  fs::create_directories(calib_dir);
  const fs::path calib = calib_dir / "C1_intrinsics.yml";
  std::ofstream(calib) << "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n";
  {
    Session session(dir);
    session.copy_bench_file(bench);
    EXPECT_THROW(session.copy_bench_file(bench), Error);  // one bench per session
    const fs::path copy = session.copy_calibration_file(calib);
    EXPECT_EQ(copy, dir / "calibration" / "C1_intrinsics.yml");
    EXPECT_THROW(session.copy_calibration_file(calib), Error);  // same name twice
    EXPECT_THROW(session.copy_calibration_file(calib_dir / "missing.yml"), Error);
    EXPECT_THROW(session.copy_bench_file(calib_dir / "missing.json"), Error);
  }
  EXPECT_EQ(read_all(dir / "bench.json"), read_all(bench));
  EXPECT_EQ(read_all(dir / "calibration" / "C1_intrinsics.yml"), read_all(calib));
  const SessionLog log = read_session(dir);
  EXPECT_EQ(log.bench_file(), dir / "bench.json");
  ASSERT_EQ(log.calibration_files().size(), 1u);
  EXPECT_EQ(log.calibration_files()[0], dir / "calibration" / "C1_intrinsics.yml");
  EXPECT_EQ(fs::path(log.manifest["bench_source"].get<std::string>()), fs::absolute(bench));
}

TEST(Session, RefusesABenchFileThatIsNotJson) {
  const fs::path dir = fresh_dir("badbench");
  const fs::path src = fresh_dir("badbench_src");
  fs::create_directories(src);
  std::ofstream(src / "bench.json") << "{ \"name\": ";
  Session session(dir);
  try {
    session.copy_bench_file(src / "bench.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bench.json"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "bench.json"));
}

TEST(Session, SavesFramesAsPngWithTheirTruth) {
  const fs::path dir = fresh_dir("frames");
  cv::Mat grey(48, 64, CV_8UC1);
  cv::randu(grey, 0, 255);
  cv::Mat colour(20, 30, CV_8UC3, cv::Scalar(10, 200, 30));
  fs::path first, second;
  {
    Session session(dir);
    first = session.save_frame("C1", grey, {"align000", "measure B", 1}, nlohmann::json{{"frame_id", 7}});
    second = session.save_frame("CCD 3/eye", colour, {"peg002", "approach", 2});
    EXPECT_EQ(session.frames_saved(), 2);
    EXPECT_THROW(session.save_frame("C1", cv::Mat()), Error);
    EXPECT_THROW(session.save_frame("", grey), Error);
  }
  EXPECT_EQ(first, dir / "frames" / "00000_C1.png");
  EXPECT_EQ(second, dir / "frames" / "00001_CCD_3_eye.png");
  const cv::Mat back = cv::imread(first.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(back, grey, cv::NORM_INF), 0.0);
  // No temporary files are left beside the frames.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir / "frames")) {
    ++files;
    EXPECT_EQ(e.path().extension(), ".png") << e.path();
  }
  EXPECT_EQ(files, 2);

  const SessionLog log = read_session(dir);
  const auto frames = log.of_kind("frame");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0]->payload["file"], "frames/00000_C1.png");
  EXPECT_EQ(frames[0]->payload["camera"], "C1");
  EXPECT_EQ(frames[0]->payload["width"], 64);
  ASSERT_TRUE(frames[0]->truth.has_value());
  EXPECT_EQ((*frames[0]->truth)["frame_id"], 7);
  EXPECT_EQ(frames[1]->payload["camera"], "CCD 3/eye");
  EXPECT_EQ(frames[1]->context.procedure, "peg002");
  const SessionReplay replay(log);
  EXPECT_EQ(cv::norm(replay.load_frame(*frames[1]), colour, cv::NORM_INF), 0.0);
  EXPECT_THROW(replay.load_frame(log.records[0]), Error);
}

// A procedure that logs through the adapter: two stages, a measurement each step, and a fault.
class LoggedCounter : public Procedure {
 public:
  LoggedCounter(Session* session, int target, int fail_at) : log_(session, *this), target_(target), fail_at_(fail_at) {}
  std::string name() const override { return "counter"; }

 protected:
  void do_step() override {
    enter_stage(count_ < target_ / 2 ? "first half" : "second half");
    log_.log(record_kind::kMeasurement, {{"count", count_}}, nlohmann::json{{"count", count_}});
    if (count_ == fail_at_) throw std::runtime_error("sensor lost");
    if (++count_ == target_) succeed();
  }
  void on_transition(const std::string& what) override { log_.transition(what); }

 private:
  ProcedureLog log_;
  int target_;
  int fail_at_;
  int count_ = 0;
};

TEST(Session, TheProcedureAdapterLogsStagesResultsAndFaults) {
  const fs::path dir = fresh_dir("procedure");
  {
    Session session(dir);
    LoggedCounter ok(&session, 4, -1);
    while (!is_finished(ok.step())) {
    }
    LoggedCounter bad(&session, 10, 2);
    while (!is_finished(bad.step())) {
    }
    LoggedCounter aborted(&session, 10, -1);
    aborted.step();
    aborted.abort("operator pressed stop");
  }
  const SessionLog log = read_session(dir);
  const auto stages = log.of_kind("stage", "counter");
  ASSERT_EQ(stages.size(), 4u);  // ok: two stages; bad: one; aborted: one
  EXPECT_EQ(stages[0]->payload["stage"], "first half");
  EXPECT_EQ(stages[0]->context.step, 1);
  EXPECT_EQ(stages[1]->payload["stage"], "second half");
  EXPECT_EQ(stages[1]->context.step, 3);
  const auto results = log.of_kind("result");
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0]->payload["state"], "succeeded");
  EXPECT_EQ(results[0]->context.step, 4);
  const auto faults = log.of_kind("fault");
  ASSERT_EQ(faults.size(), 2u);
  EXPECT_EQ(faults[0]->payload["state"], "failed");
  EXPECT_EQ(faults[0]->payload["reason"], "sensor lost");
  EXPECT_EQ(faults[0]->context.stage, "first half");
  EXPECT_EQ(faults[0]->context.step, 3);
  EXPECT_EQ(faults[1]->payload["state"], "aborted");
  EXPECT_EQ(faults[1]->payload["reason"], "operator pressed stop");
  EXPECT_EQ(log.of_kind("measurement").size(), 4u + 3u + 1u);
  // Without a session the same procedure runs and logs nothing.
  LoggedCounter silent(nullptr, 2, -1);
  while (!is_finished(silent.step())) {
  }
  EXPECT_EQ(silent.state(), ProcedureState::kSucceeded);
}

// The crash: a child logs records as fast as it can and reports each seq through a pipe once
// log() has returned; the parent kills it with SIGKILL at an arbitrary point. Every reported
// record must be in the log, in order, and the log must read back (a cut last line tolerated).
TEST(Session, AChildKilledMidRunLosesNothingItWasToldWasWritten) {
  const fs::path dir = fresh_dir("crash");
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fds[0]);
    try {
      SessionOptions options;
      options.sync_every_record = false;  // the kernel keeps what write() took; speed up the loop
      Session session(dir, options);
      const std::string filler(300, 'x');
      for (std::uint64_t i = 0;; ++i) {
        const std::uint64_t seq = session.log(record_kind::kMeasurement, {{"i", i}, {"filler", filler}});
        if (::write(pipe_fds[1], &seq, sizeof seq) != sizeof seq) ::_exit(3);
      }
    } catch (...) {
      ::_exit(2);
    }
  }
  ::close(pipe_fds[1]);
  std::uint64_t last_acknowledged = 0;
  int acknowledged = 0;
  while (acknowledged < 500) {
    std::uint64_t seq = 0;
    if (::read(pipe_fds[0], &seq, sizeof seq) != sizeof seq) break;
    last_acknowledged = seq;
    ++acknowledged;
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ::close(pipe_fds[0]);
  ASSERT_EQ(acknowledged, 500) << "the child stopped logging early (status " << status << ")";
  ASSERT_TRUE(WIFSIGNALED(status));

  const SessionLog log = read_session(dir);
  EXPECT_FALSE(log.ended_cleanly);
  ASSERT_GE(log.records.size(), last_acknowledged + 1);
  for (std::size_t i = 1; i < log.records.size(); ++i) {
    EXPECT_EQ(log.records[i].payload["i"].get<std::uint64_t>(), i - 1);
  }
}

// A full disk (a file-size limit in a child, SIGXFSZ ignored as loupe's main() does): the record
// that meets it fails with an error naming the log, the records before it stay, and the session
// reads back (the cut record dropped and flagged).
TEST(Session, AFullDiskFailsTheRecordThatMeetsItAndKeepsTheOthers) {
  const fs::path dir = fresh_dir("full_disk");
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fds[0]);
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{20000, 20000};  // bytes per file
    ::setrlimit(RLIMIT_FSIZE, &limit);
    std::string message = "no error";
    try {
      SessionOptions options;
      options.sync_every_record = false;
      Session session(dir, options);
      const std::string filler(300, 'x');
      for (int i = 0; i < 1000; ++i) session.log(record_kind::kMeasurement, {{"i", i}, {"filler", filler}});
    } catch (const Error& e) {
      message = e.what();
    }
    if (::write(pipe_fds[1], message.data(), message.size()) < 0) ::_exit(3);
    ::_exit(0);
  }
  ::close(pipe_fds[1]);
  std::string message;
  char buffer[512];
  for (ssize_t n; (n = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0;) message.append(buffer, static_cast<std::size_t>(n));
  ::close(pipe_fds[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
  EXPECT_NE(message.find("log.jsonl: cannot append record"), std::string::npos) << message;
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;

  const SessionLog log = read_session(dir);
  EXPECT_FALSE(log.ended_cleanly);  // the end record met the full disk too
  EXPECT_GT(log.records.size(), 40u);
  EXPECT_LT(log.records.size(), 80u);
  EXPECT_LE(fs::file_size(dir / "log.jsonl"), 20000u);
}

}  // namespace
}  // namespace loupe::assembly
