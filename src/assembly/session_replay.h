#pragma once
// Reads a session folder (session.h, docs/session-format.md) back and feeds its records in the
// order they were written: to rebuild a report, to re-run an estimator on the recorded
// measurements and frames, or to step through a run in the GUI. A crash can cut the log's last
// line short: that line is dropped and flagged (truncated_last_line), never an error. Any other
// malformed line is an error naming the file and the line number.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "assembly/session.h"

namespace loupe::assembly {

struct SessionLog {
  std::filesystem::path folder;
  nlohmann::json manifest;              // session.json
  std::vector<SessionRecord> records;   // in the order written (seq 0, 1, 2, ...)
  bool truncated_last_line = false;     // a crash cut the last line; it was dropped
  bool ended_cleanly = false;           // the last record is session_end

  // The bench file and calibration files copied into the session (empty / none if absent).
  std::filesystem::path bench_file() const;
  std::vector<std::filesystem::path> calibration_files() const;
  // Records of one kind (and, if given, one procedure), in order.
  std::vector<const SessionRecord*> of_kind(const std::string& kind, const std::string& procedure = "") const;
};

struct SessionReadOptions {
  // Check that seq counts 0, 1, 2, ... with no gap (a gap means lines were lost or edited).
  bool check_sequence = true;
};

// Reads session.json and log.jsonl of `folder`. Throws loupe::Error naming the file (and line
// and key) for a missing or malformed manifest or log.
SessionLog read_session(const std::filesystem::path& folder, const SessionReadOptions& options = {});

// Parses the lines of a JSONL log (`file` names it in errors). The last line, if it has no
// newline and does not parse, is treated as cut by a crash: dropped, and *truncated set.
std::vector<SessionRecord> parse_session_log(const std::string& text, const std::string& file,
                                             bool* truncated = nullptr,
                                             const SessionReadOptions& options = {});

// Feeds a session's records in order, one at a time or all at once, optionally only some kinds.
class SessionReplay {
 public:
  explicit SessionReplay(SessionLog log);

  const SessionLog& log() const { return log_; }
  // Only records of these kinds are fed (all when empty).
  void set_kinds(std::set<std::string> kinds);

  bool done() const;
  // The next record to be fed, or nullptr at the end; next() also moves past it.
  const SessionRecord* peek() const;
  const SessionRecord* next();
  // Feeds, in order, every remaining record whose bench time is <= t (records without a bench
  // time are fed as they come) and stops before the first later one. Returns how many.
  int advance_to_bench_time(double t_s, const std::function<void(const SessionRecord&)>& sink);
  // Feeds every remaining record; returns how many.
  int feed_all(const std::function<void(const SessionRecord&)>& sink);
  void rewind() { position_ = 0; }

  // The image of a "frame" record (payload.file under the session folder). Throws naming the
  // file when it is not a frame record or the image cannot be read.
  cv::Mat load_frame(const SessionRecord& frame_record) const;

 private:
  bool wanted(const SessionRecord& record) const;
  void skip_unwanted();

  SessionLog log_;
  std::set<std::string> kinds_;
  std::size_t position_ = 0;
};

}  // namespace loupe::assembly
